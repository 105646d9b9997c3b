#!/usr/bin/env python3
"""What incompressible theory says the violent hard cases' fastest fluid is, at each spacing.

Pressure-impulse theory (Cooker & Peregrine 1995, "Pressure-impulse theory for liquid impact
problems", J. Fluid Mech. 297, eqs. 2.1-2.4; Batchelor 1967, section 6.10): when a box of liquid
meets a rigid wall the pressure impulse P = integral of p dt over the impact satisfies Laplace's
equation in the box, P = 0 on its free faces, dP/dn = 0 on a wall it only slides along, and
dP/dn = -rho V on the face it hits at speed V (n pointing into the liquid). The velocity just
after the impact is u = u_before - grad P / rho. Near an edge where the struck face meets a free
face the tangential part of grad P / rho grows like (2 V / pi) log(1 / distance) (locally
P = -rho V y - (2 rho V / pi) Re(z log z); the free-free series below sum to
-(2/pi) log tan(pi s / 2 W) across a free-free width W), so the speed the continuum gives at
the lattice site nearest such an edge rises without bound as the spacing refines. That is the
velocity the instant after the impact; the flow that follows (the block pressing on, the
sheets meeting other walls) is not covered by the theory.

For each shipped impact scene (data/scenes/impact_*.json) this prints, at spacings from the
scene's 2 cm down, the fastest speed of the series at the block's lattice sites (particle
centres at (k + 1/2) dx from its faces, as tait seeds a box), against the bound of issue 15,
3 x (fastest initial speed + sqrt(2 g H_tank)), and what the impact leaves of the momentum along
the struck faces' normals and of the kinetic energy, as means over the lattice (for one struck
face the series gives both exactly, I / (M V) taken: Kelvin's impulse-energy relation). The
sites are (k + 1/2) length / n with n = round(length / dx): tait seeds a global lattice, which
moves the figures by about 0.1 m/s.

  scripts/study/pressure_impulse.py [--modes 400]
"""
import argparse
import math

import numpy as np


def modes(length, kind, count):
    """Transverse eigenfunctions on [0, length] and the coefficients of 1 in them.

    kind "ff": free at both ends (P = 0): sin(k s), k = (2j + 1) pi / length.
    kind "wf": a wall at s = 0 (dP/ds = 0), free at s = length: cos(k s), k = (j + 1/2) pi / length.
    """
    j = np.arange(count)
    if kind == "ff":
        k = (2 * j + 1) * math.pi / length
        c = 4.0 / ((2 * j + 1) * math.pi)
        return k, c, np.sin, lambda x: np.cos(x)
    k = (j + 0.5) * math.pi / length
    c = 2.0 * (-1.0) ** j / ((j + 0.5) * math.pi)
    return k, c, np.cos, lambda x: -np.sin(x)


def impact(size, kinds, speed, sites, count):
    """Velocity change on a lattice of a box struck on its face xi = 0 at `speed`.

    size = (L_xi, L_s, L_t); kinds = the transverse kinds of s and t; sites = the site
    coordinates along xi, s and t. Returns (du_xi, du_s, du_t) with shape (xi, s, t), the velocity
    change toward +xi, +s, +t (du_xi = speed on the struck face), and the impulse over M speed.
    """
    length = size[0]
    ks, cs, fs, dfs = modes(size[1], kinds[0], count)
    kt, ct, ft, dft = modes(size[2], kinds[1], count)
    k = np.sqrt(ks[:, None] ** 2 + kt[None, :] ** 2)
    coef = cs[:, None] * ct[None, :]
    xs, ss, ts = sites
    fs_v, dfs_v = fs(np.outer(ss, ks)), dfs(np.outer(ss, ks)) * ks
    ft_v, dft_v = ft(np.outer(ts, kt)), dft(np.outer(ts, kt)) * kt
    shape = (len(xs), len(ss), len(ts))
    du = [np.empty(shape) for _ in range(3)]
    for a, xi in enumerate(xs):
        # cosh(k (L - xi)) / cosh(k L) and sinh(k (L - xi)) / cosh(k L), overflow-free.
        e = np.exp(-k * xi) / (1 + np.exp(-2 * k * length))
        cosh_ratio = e * (1 + np.exp(-2 * k * (length - xi)))
        sinh_ratio = e * (1 - np.exp(-2 * k * (length - xi)))
        du[0][a] = speed * fs_v @ (coef * cosh_ratio) @ ft_v.T
        du[1][a] = -speed * dfs_v @ (coef * sinh_ratio / k) @ ft_v.T
        du[2][a] = -speed * fs_v @ (coef * sinh_ratio / k) @ dft_v.T
    share = float(np.sum(coef**2 * np.tanh(k * length) / (4 * k * length)))
    return du, share


def lattice(length, spacing):
    n = max(1, round(length / spacing))
    return (np.arange(n) + 0.5) * length / n


def wall_case(size, speed, spacing, count):
    """A block on the floor thrown at `speed` face-on into a wall (free top, sides and back);
    also the head-on case, whose plane of symmetry is such a wall. Returns the fastest site's
    speed, the lattice means of the momentum along the normal and of the kinetic energy after
    the impact (shares of the start), and the series' exact share taken."""
    sites = [lattice(s, spacing) for s in size]
    du, share = impact(size, ("wf", "ff"), speed, sites, count)
    u2 = (du[0] - speed) ** 2 + du[1] ** 2 + du[2] ** 2
    kept = float(1 - du[0].mean() / speed)
    return float(np.sqrt(u2.max())), kept, float(u2.mean() / speed**2), share


def corner_case(size, velocity, spacing, count):
    """A cube thrown diagonally into a corner: it meets the floor (y) and one wall (z) at once,
    its x component runs on towards the far wall. Superposition of the two struck faces, each
    solved with the other as a wall the fluid slides along (the boundary conditions add up on
    every face). Returns as wall_case, the momentum kept being the mean of the y and z ones."""
    lx, ly, lz = size
    vx, vy, vz = velocity
    x, y, z = (lattice(s, spacing) for s in size)
    # Struck on y = 0: xi = y, s = z (wall at z = 0), t = x (free ends).
    du_y, _ = impact((ly, lz, lx), ("wf", "ff"), vy, (y, z, x), count)
    # Struck on z = 0: xi = z, s = y (the floor at y = 0), t = x.
    du_z, _ = impact((lz, ly, lx), ("wf", "ff"), vz, (z, y, x), count)
    # Into (y, z, x) order: the first is already (y, z, x); the second is (z, y, x).
    ux = vx + du_y[2] + np.transpose(du_z[2], (1, 0, 2))
    uy = -vy + du_y[0] + np.transpose(du_z[1], (1, 0, 2))
    uz = -vz + du_y[1] + np.transpose(du_z[0], (1, 0, 2))
    u2 = ux**2 + uy**2 + uz**2
    kept = float(0.5 * (-uy.mean() / vy - uz.mean() / vz))
    return float(np.sqrt(u2.max())), kept, float(u2.mean() / (vx**2 + vy**2 + vz**2)), None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", type=int, default=400, help="terms of each series")
    args = ap.parse_args()
    g = 9.81
    spacings = [0.02, 0.014, 0.01, 0.005, 0.0025, 0.00125]
    # The shipped scenes' blocks, speeds and tank heights (data/scenes/impact_*.json).
    cases = [("impact_into_wall", "wall", (0.2, 0.2, 0.2), 20.0, 0.5),
             ("impact_head_on", "wall", (0.25, 0.2, 0.2), 5.0, 0.4),
             ("impact_into_corner", "corner", (0.2, 0.2, 0.2), 30.0, 0.5)]
    print("| scene | spacing, mm | theory's fastest site, m/s | x initial speed | x bound | "
          "momentum kept along the struck normal(s) | kinetic energy kept |")
    print("|---|---|---|---|---|---|---|")
    for name, kind, size, speed, tank in cases:
        bound = 3 * (speed + math.sqrt(2 * g * tank))
        for dx in spacings:
            if kind == "wall":
                fastest, kept, energy, share = wall_case(size, speed, dx, args.modes)
            else:
                c = speed / math.sqrt(3)
                fastest, kept, energy, share = corner_case(size, (c, c, c), dx, args.modes)
            print(f"| {name} | {1000 * dx:g} | {fastest:.1f} | {fastest / speed:.2f} | "
                  f"{fastest / bound:.2f} | {kept:.3f} | {energy:.3f} |")
        if share is not None:
            print(f"| {name}: the series' share taken, I / (M V), of the momentum and the kinetic "
                  f"energy: {100 * share:.1f}% (bound {bound:.1f} m/s) | | | | | | |")
        else:
            print(f"| {name}: bound {bound:.1f} m/s | | | | | | |")


if __name__ == "__main__":
    main()
