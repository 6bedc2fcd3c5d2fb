"""The coordinate sets, one module and one :class:`~symbio.formulations.base.Formulation`
each; :mod:`symbio.formulations` finds every module here, so adding a set is adding a
module."""
