"""The thesis's case studies, each a :class:`CaseStudy` with ``.system`` and ``.sdc``."""

from ._case import CaseStudy
from .erdem import ErdemCase, erdem
from .load_cell import LoadCellCase, load_cell
from .vibratory_feeder import BangOff, FeederCase, vibratory_feeder

__all__ = ["BangOff", "CaseStudy", "ErdemCase", "FeederCase", "LoadCellCase", "erdem",
           "load_cell", "vibratory_feeder"]
