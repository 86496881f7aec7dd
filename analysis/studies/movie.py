"""Stage of the pictures of a scene's disc run: frames of the first run of its ``[discs]``
sweep, replayed from the same seed (same initial state, same deterministic dynamics), so
the movie shows the start of the very run the scene's tables come from."""

import time

from ..executors import replica_seeds
from ..pictures import Box, record_frames
from ..scene import Field, positive_float, register_section
from ..stages import stage
from ..tasks import new_disc_simulation
from .discs import disc_settings, run_system

register_section("movie", {
    "t_end": positive_float(300.0, "simulated time the movie covers, from the start of the run"),
    "n_frames": Field("int", 90, "frames of the movie (the last one is the snapshot)", lo=2, hi=2000),
    "fps": Field("int", 12, "frames per second of the GIF", lo=1, hi=60),
}, "pictures of the first disc run of the scene's [discs] section")


@stage("disc_movie", reads=("system", "discs", "movie"))
def _disc_movie(settings, deps, ctx):
    d = disc_settings(settings)
    m = settings["movie"]
    s = run_system(settings)
    seed = replica_seeds(d["seed"], len(d["hs"]) * d["n_replicas"])[0]
    c0 = time.process_time()
    sim = new_disc_simulation(s.params(), d["N"], d["hs"][0], d["sample_dt"], d["tc"], d["v_elastic"], seed)
    frames = record_frames(sim, m["t_end"], m["n_frames"])
    eps = sim.eps
    return {"frames": frames, "box": Box.of(sim), "eps": (eps.t.to_numpy(), eps.eps.to_numpy()),
            "fps": m["fps"], "N": d["N"], "h": d["hs"][0], "W": s.W, "seed": d["seed"],
            "cpu_time": time.process_time() - c0, "pair_collisions": sim.counts["pair"]}
