"""VHDL emitter (work in progress)."""
from __future__ import annotations
from dsgen.templates import environment

GENERIC_BANNER = "-- dsgen generic entity (unit test build)"


def render_generic_entity(name: str, banner: str = GENERIC_BANNER) -> str:
    return environment("vhdl").get_template(f"{name}.vhd.j2").render(banner=banner)


def halving_steps(k: int) -> tuple[int, ...]:
    """Partner offsets of the halving accumulations of ``sum_of_products`` for *k* products.

    ``half[s] = ceil(len_s / 2)``, ``len_0 = k``, ``len_{s+1} = half[s]``, until one register
    is left: ``len(half) = ceil(log2 k)``.
    """
    out: list[int] = []
    n = k
    while n > 1:
        n = (n + 1) // 2
        out.append(n)
    return tuple(out)


def int_vector_literal(values) -> str:
    """A VHDL ``integer_vector`` aggregate (named for one element, a dummy ``(0 => 0)`` when empty)."""
    vals = [int(v) for v in values]
    if not vals:
        return "(0 => 0)"
    if len(vals) == 1:
        return f"(0 => {vals[0]})"
    return "(" + ", ".join(str(v) for v in vals) + ")"
