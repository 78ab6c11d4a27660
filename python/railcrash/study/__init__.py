"""The reference study (``docs/REFERENCE_STUDY.md``) as an application of the library: the
code that is about that study, apart from the library it runs on.

- ``components``: its component tests and maps, run in the multibody model (the car-body
  test, the joint map, imperfect trains and their ensembles, the knife edges, the
  linearised stability).
- ``design``: its design rules as checks (a coupler's kink and buckling loads against the
  car-body ends it sits between).
- ``calibration``: calibrate the unknowns on two of its models over imperfect trains,
  predict the other two.
- ``report``: ``railcrash study reference``: everything run (the stages) and reported:
  ``results`` types what they found (``study.json``), ``findings`` writes the sentences
  from it, ``plots`` draws the figures and ``html`` renders the page (``templates/``);
  the figures and the page need ``pip install 'railcrash[report]'``.

The components' names are importable from here (``railcrash.study.joint_map``).
"""

from __future__ import annotations

from .components import *  # noqa: F403
from .components import END_GAPS, INPUTS, JOINT_STIFFNESSES, SEEDS
from .components import __all__ as _components

__all__ = [*_components, "END_GAPS", "INPUTS", "JOINT_STIFFNESSES", "SEEDS"]
