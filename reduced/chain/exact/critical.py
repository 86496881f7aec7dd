"""The critical law of the simplified chain at the pitchfork mu = 4, and its limits
(docs/physics.md, 'The critical point').

With ``u(eps) = ln W+/W- = 2 ln((1 - 2 eps)/(1 + 2 eps)) + 2 mu eps
= 2 (mu - 4) eps - (32/3) eps^3 + O(eps^5)``, detailed balance sums to
``ln pi = N [(mu - 4) eps^2 - (8/3) eps^4 + O(eps^6)]`` plus a smooth prefactor. At
mu = 4, in ``x = N^(1/4) eps``, the law tends to ``p(x) = exp(-c x^4) / Z`` with
``c = 8/3``. From ``int_0^inf x^k exp(-c x^4) dx = Gamma((k+1)/4) / (4 c^((k+1)/4))``:

- ``sqrt(N) <eps^2> -> <x^2> = Gamma(3/4) / (Gamma(1/4) sqrt(c))`` (= 0.206975...);
- ``N <eps^4> -> <x^4> = 1 / (4 c)``;
- the Binder cumulant ``U = 1 - <eps^4> / (3 <eps^2>^2) -> 1 - Gamma(1/4)^2 /
  (12 Gamma(3/4)^2)`` (= 0.270520...), the crossing value of U(h) curves of
  different N at the critical height.

All approach their limits with relative corrections O(N^(-1/2)).
"""

import math

from scipy.special import gamma

# plain floats (scipy's gamma returns numpy scalars, whose repr shows in signatures)
C_QUARTIC = 8.0 / 3.0  # p(x) ~ exp(-C_QUARTIC x^4) at mu = 4, x = N^(1/4) eps
X2_LIMIT = float(gamma(0.75) / (gamma(0.25) * math.sqrt(C_QUARTIC)))   # lim sqrt(N) <eps^2>
X4_LIMIT = 1.0 / (4.0 * C_QUARTIC)                                        # lim N <eps^4>
BINDER_LIMIT = float(1.0 - gamma(0.25) ** 2 / (12.0 * gamma(0.75) ** 2))  # = 1 - X4 / (3 X2^2)

__all__ = ["C_QUARTIC", "X2_LIMIT", "X4_LIMIT", "BINDER_LIMIT"]
