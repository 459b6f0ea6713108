"""The thesis's case studies, each a :class:`CaseStudy` with ``.system`` and ``.sdc``."""

from ._case import CaseStudy
from .erdem import ErdemCase, erdem
from .load_cell import LoadCellCase, load_cell

__all__ = ["CaseStudy", "ErdemCase", "LoadCellCase", "erdem", "load_cell"]
