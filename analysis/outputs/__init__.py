"""The outputs: each module registers the writers of one family of scenes, which turn
what the stages computed into tables, figures and a paragraph of the report. Writers
compute nothing that takes time and always run."""

from . import compartments, critical, discs, hopping, memory, movie, rare, stiff, switching, theory, variance, work_precision  # noqa: F401
