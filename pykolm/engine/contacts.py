"""Contact forces, energy and virial stress of a configuration."""
from dataclasses import dataclass

import numpy as np

from .core import DEFAULT_SKIN, make_engine, to_user_order


@dataclass(frozen=True)
class Contacts:
    """Harmonic contacts of a configuration (k = 1, units of k d0).

    forces: (N, 2) net contact force on each disk, F_i = sum_j f_ij with
        f_ij = (Ri + Rj - r_ij) n_ij, n_ij = (r_i - r_j)/r_ij (nearest image).
    energy: U = sum_{i<j} (Ri + Rj - r_ij)^2 / 2.
    n_contacts: number of overlapping pairs.
    stress: 2x2 array, DESIGN.md signs, area L^2:
        stress[0, 1] = stress[1, 0] = sigma_xy = -(1/L^2) sum f_ij,x y_ij  (> 0 under positive shear)
        stress[0, 0] = sigma_xx = +(1/L^2) sum f_ij,x x_ij  (pressure-like, > 0)
        stress[1, 1] = sigma_yy = +(1/L^2) sum f_ij,y y_ij  (pressure-like, > 0)
    pressure: (sigma_xx + sigma_yy) / 2.
    max_force: max_i |F_i|.
    """

    forces: np.ndarray
    energy: float
    n_contacts: int
    stress: np.ndarray
    pressure: float
    max_force: float


def contacts_from_engine(engine):
    """Contacts of an engine's current configuration (user order)."""
    fx, fy, obs = engine.forces()
    fx, fy = to_user_order(engine, fx, fy)
    stress = np.array([[obs["sigma_xx"], obs["sigma_xy"]], [obs["sigma_xy"], obs["sigma_yy"]]])
    return Contacts(forces=np.column_stack([fx, fy]), energy=obs["energy"],
                    n_contacts=int(obs["n_contacts"]), stress=stress,
                    pressure=0.5 * (obs["sigma_xx"] + obs["sigma_yy"]),
                    max_force=obs["max_force"])


def contact_forces(state, *, skin=DEFAULT_SKIN):
    """Forces, energy, contact number and stress of `state` (see Contacts).

    Computed in C with a cell list + Verlet list of `skin` (d0, or "auto");
    the forces do not depend on it, the sums over disks to rounding. Raises
    BoxTooSmallError when L <= 2 (largest Ri + Rj).
    """
    return contacts_from_engine(make_engine(state, skin))
