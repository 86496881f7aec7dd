"""
A rare switch by forward flux sampling
======================================

A mean first-passage time of 1e12 cannot be waited for. Forward flux sampling (docs/physics.md,
'Forward flux sampling') splits the passage from state A (``eps <= -eps*``) to state B
(``eps >= +eps*``) at interfaces ``lambda_0 < lambda_1 < ...`` in eps: the rate of
leaving A through ``lambda_0``, from a run in A, times the product of the conditional
probabilities ``P(lambda_{i+1} | lambda_i)`` of reaching the next interface before
falling back to A, each estimated from many short trials started where the previous
interface was reached. Independent replicas give the error bar.

Here: the simplified chain at ``mu = 5`` with N = 400 discs, whose exact mean first-passage
time from A to B is known, estimated by forward flux sampling with 10% relative error wanted.
"""

import matplotlib.pyplot as plt
import numpy as np

from reduced.chain import exact
from reduced.rare import splitting_mfpt
from reduced.theory.models import SimplifiedFlux

model = SimplifiedFlux(N=400, mu=5.0)
res = splitting_mfpt(model, rel_error=0.1, rng=2024, progress=False)
tau = exact.mfpt(model, eps_start=res.eps_start, eps_target=res.eps_target)  # from A's edge to B
print(f"forward flux sampling: {res.mfpt:.3e} +- {res.stderr:.1e} "
      f"({len(res.interfaces)} interfaces, {len(res.replica_log_mfpt)} replicas, {res.cpu_time:.1f} s CPU)")
print(f"exact chain:           {tau:.3e}   (ratio {res.mfpt / tau:.3f})")

fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
ax.semilogy(res.interfaces[1:], np.exp(np.cumsum(np.log(res.p_cond))), "o-", ms=3)
ax.set(xlabel="interface lambda_i  (eps)", ylabel="P(reach lambda_i | left A)",
       title=f"N = 400, mu = 5: MFPT from A to B {res.mfpt:.2e} (exact {tau:.2e})")
plt.show()
