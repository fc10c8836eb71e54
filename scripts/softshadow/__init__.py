"""The soft-shadow study (paper §5.1, Fig. 9): checkout code, not part of the sampler's
wheel.  ``scripts/compare.py`` runs it; it needs the ``study`` extra
(``pip install '.[study]'``) and the sampler (``mitsuba_art``)."""
