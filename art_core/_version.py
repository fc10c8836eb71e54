"""The version of art_core, recorded in the provenance of the tables it builds."""

__version__ = "0.1.0"
