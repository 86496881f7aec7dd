"""The studies: each module registers the stages and outputs of one family of scenes."""

from . import theory  # noqa: F401  (registers stages and outputs)
