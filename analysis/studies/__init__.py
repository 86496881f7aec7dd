"""The studies: each module registers the stages and outputs of one family of scenes."""

from . import critical, discs, hopping, rare, stiff, switching, theory, variance, work_precision_study  # noqa: F401  (register stages and outputs)
