"""The studies: each module declares its scene sections (with every default) and
registers the stages that compute what one family of scenes needs. Writers live in
``analysis.outputs``, so that a change to a figure never invalidates a cached stage."""

from . import (collapse, compartments, critical, crosscheck, discs, fig2, fig3, fig4, granular_rates, hopping, memory, movie, rare,  # noqa: F401
               stiff, switching, theory, variance, windowed, work_precision)
