"""States the exact chain's tests start from: the mode of the upper well and the centre."""


def mode_and_centre(m):
    """(n at the outermost fixed point, N // 2) of flux model ``m``."""
    from reduced.chain import exact

    eps_m = exact.fixed_points(m)[-1].eps
    return int(round(m.N * (0.5 + eps_m))), m.N // 2
