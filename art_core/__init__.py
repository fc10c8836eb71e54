"""ART -- Adaptive Regular Tiles: a lookup-table blue-noise sampler.

One sample per tile on a regular lattice of Thue-Morse-identified tiles
(Ahmed et al., "ART"), recursive, progressive and multi-class.

Modules, one per concept of the paper:

``ids``       Thue-Morse tile IDs, successors, children, environments (§3)
``optimize``  Algorithm 1 on the toroidal environment; snap-aware refinement (§4.1)
``snap``      self-similar positions by digit concatenation (§4.2)
``rank``      void-and-cluster ranking of the children (§4.3)
``build``     the construction pipeline and the recorded shipped tables (§4.1-4.3)
``table``     the lookup table: format, validation, shipped tables (§4.3)
``sequence``  progressive sequences, Algorithm 2 (NumPy reference and Dr.Jit)
``scramble``  hashes, Kensler permutations and Owen scrambles of 32-bit digits
``samples``   what the sampler delivers to a pixel's dimension (NumPy reference), the ``ART`` engine
``lattice``   uniform level-0 lattices, aperiodic and periodic
``device``    Dr.Jit building blocks: device tables, symmetries, the digital shift
``flips``     the spaced nets' flips as data (``nets``: their build-time search)
``density``   densities and their max-pyramid for adaptive sampling (§5.2)
``adaptive_setup``  the tile grid, arguments and results both adaptive paths share
``adaptive``  adaptive sampling and importance sampling, NumPy reference (§5.2)
``adaptive_drjit``  the same descent in Dr.Jit
``analysis``  spectra, spacing and integration error of point sets
``plots``     Fig. 10-style figures, PNG output
``validate``  the package's argument check

>>> import art_core
>>> art_core.ART(seed=1).random(4).shape
(4, 2)
"""

from . import _llvm
from ._version import __version__

_llvm.configure_environment()  # no-op when the start-up hook already ran or drjit is loaded

from .ids import ThueMorseIDs, periodic_environment, thue_morse  # noqa: E402
from .lattice import lattice, lattice_np  # noqa: E402
from .samples import ART  # noqa: E402
from .sequence import sample, sample_np  # noqa: E402
from .table import Table, TableError, load_table, random_table, tables  # noqa: E402

__all__ = ["ThueMorseIDs", "periodic_environment", "thue_morse", "Table", "TableError",
           "load_table", "random_table", "tables", "ART", "sample", "sample_np",
           "lattice", "lattice_np", "__version__"]
