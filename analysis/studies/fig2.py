"""Stage of the paper's Fig. 2 with the discs: the simulated column
(``particles.paper_profile_case``) beside the theory's profiles."""

import time

from ..scene import positive_float, register_section, seed_field, Field
from ..stages import stage
from .theory import system_of

register_section("disc_profile", {
    "t_warmup": Field("float", 300.0, "simulated time discarded before averaging", lo=0.0),
    "t_average": positive_float(2000.0, "simulated time the profile is averaged over"),
    "seed": seed_field(0),
    "dz": positive_float(0.02, "bin width of the simulated profile"),
}, "the event-driven column of [profile] (its N, the system's W)")


@stage("disc_profile", reads=("system", "profile.N", "disc_profile"))
def _disc_profile(settings, deps, ctx):
    from particles import paper_profile_case
    s = system_of(settings)
    d = settings["disc_profile"]
    c0 = time.process_time()
    df = paper_profile_case(N=settings["profile"]["N"], W=s.W, r=s.r, e=s.e, v_b=s.v_b, t_warmup=d["t_warmup"],
                            t_average=d["t_average"], rng=d["seed"], dz=d["dz"], progress=False)
    return {"table": df[["z", "n", "T"]].copy(), "captured": df.attrs["captured"], "seed": d["seed"],
            "cpu_time": time.process_time() - c0, "pair_collisions": df.attrs["counts"]["pair"]}
