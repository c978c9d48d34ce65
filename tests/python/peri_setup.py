"""Input-script pieces shared by the tests: a PMB steel block on a simple-cubic lattice."""
import math

E = 191.0e9          # Pa, maraging steel (the paper's material)
RHO = 8000.0         # kg/m^3
S0 = 0.01            # critical stretch
HORIZON_RATIO = 3.015


def micromodulus(delta, e=E):
    """Bond-based 3-D PMB micromodulus at nu = 1/4: c = 12 E / (pi delta^4)."""
    return 12.0 * e / (math.pi * delta ** 4)


def block(nx, ny, nz, dx=0.002, plugin=None, boundary="s s s", alpha=0.0, s0=S0, ratio=HORIZON_RATIO,
          origin=(0, 0, 0), extra_box=0):
    """Commands that make an nx x ny x nz block of PMB particles with spacing dx (SI units).

    The block spans lattice units [origin, origin + n - 1] in each direction (points on integers)."""
    delta = ratio * dx
    ox, oy, oz = origin
    lines = [
        "units si",
        f"boundary {boundary}",
        "atom_style peri",
        "atom_modify map array",
        f"lattice sc {dx}",
        f"region box block {ox - 0.5 - extra_box} {ox + nx - 0.5 + extra_box} {oy - 0.5} {oy + ny - 0.5} "
        f"{oz - 0.5} {oz + nz - 0.5} units lattice",
        "create_box 1 box",
        "create_atoms 1 box",
        f"set group all density {RHO}",
        f"set group all volume {dx ** 3}",
        "pair_style peri/pmb",
        f"pair_coeff * * {micromodulus(delta):.10e} {delta:.10e} {s0} {alpha}",
        "neighbor 0.0001 bin",
    ]
    if plugin:
        lines.append(f"plugin load {plugin}")
    return "\n".join(lines) + "\n"


def lps_moduli(poisson, e=E):
    """Bulk and shear modulus of an isotropic solid: K = E / (3 (1 - 2 nu)), G = E / (2 (1 + nu))."""
    return e / (3.0 * (1.0 - 2.0 * poisson)), e / (2.0 * (1.0 + poisson))


def lps_block(nx, ny, nz, dx=0.002, plugin=None, poisson=0.3, style="peri/lps", s0=S0, alpha=0.0, **kw):
    """block() with a state-based pair style: peri/lps (K G delta s00 alpha), peri/ves (and its
    lambda_i 0.5, tau 1e-6 s) or peri/eps (and a yield stress far above the loads)."""
    k, g = lps_moduli(poisson)
    delta = kw.get("ratio", HORIZON_RATIO) * dx
    extra = {"peri/lps": "", "peri/lps/fast": "", "peri/ves": " 0.5 1.0e-6", "peri/eps": " 1.0e12"}[style]
    lines = block(nx, ny, nz, dx, plugin=plugin, s0=s0, alpha=alpha, **kw).splitlines()
    lines = [f"pair_style {style}" if l.startswith("pair_style") else
             f"pair_coeff * * {k:.10e} {g:.10e} {delta:.10e} {s0} {alpha}{extra}" if l.startswith("pair_coeff")
             else l for l in lines]
    return "\n".join(lines) + "\n"
