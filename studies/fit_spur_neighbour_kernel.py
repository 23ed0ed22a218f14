"""Fit of a fast face kernel of a spur gear's neighbour-tooth tables (issue 17 items 4 and 6; docs/REPRODUCTION.md
Study 14, *A fast face kernel of the spur neighbour teeth*).

What is fitted. Each neighbour block ``cross_q[T + k]`` (load on tooth 0 at profile position a, face cell j;
response on tooth k at b, cell l) of a spur gear's 3-D table is nearly a product P_k(a, b) G_k(j, l) of a profile
part and a face part (``s14_neighbour_shape.profile_face_parts``). The face part is fitted here with one form for
every gear, ``gearmod.compliance.face_coupling.neighbour_image_kernel``: a cell-averaged Gaussian of the distance
along the face plus its images at the two free face ends with weight w, with the standard deviation σ/m_n = a + b
min(s_R/m_n, 3) + c 18/z (``neighbour_kernel_sigma``). One (a, b, c, w) per tooth-offset class: k = ±1 and |k| ≥ 2.
Least squares over the face parts of the **16 spur gears of Study 14's fit half** (even indices), each gear's
residual relative to its largest entry. Reported beside it, not used: the same residual on the 16 spur gears of the
held-out half and on the **spur twins of the twelve β = 30° gears** (the same gears with β = 0;
``s14_neighbour_shape.twin_of``): rms and worst gear per class.

Run: ``GEARMOD_CACHE=... PYTHONPATH=. python studies/fit_spur_neighbour_kernel.py [--write]`` (the cached 3-D tables
of the spur gears and of the twins: no FE solve when they are cached, else each builds, minutes; 2 s with them
cached, 2026-12-18). ``--write`` stores the block ``neighbour_kernel`` in
gearmod/compliance/data/face_coupling.json (the rest unchanged; the block's ``couplings``, the face couplings that use
it, and its ``why_not_enabled`` are carried over).
"""

from __future__ import annotations

import argparse
import datetime
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import s14_fe3d_population as s14  # noqa: E402
import s14_neighbour_shape as ns  # noqa: E402
from _common import git_commit, write_data_block  # noqa: E402

NAME = "fit_spur_neighbour_kernel"
#: the helical gears whose spur twins are the check (Study 14's β = 30° gears)
TWIN_CHECK = (34, 36, 42, 44, 48, 50, 35, 39, 41, 45, 49, 51)
#: the slices of the tables (Study 14's rows: S = 10 on every gear)
SLICES = 10


def face_parts(p: dict) -> dict:
    """The spur gear ``p``'s (population entry) face parts per tooth-offset class {1: G, 2: G} of its pinion table
    (``profile_face_parts`` of the blocks k = +1, +2), with its face-cell edges over m_n, z and rim."""
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    pair = s14.spur_pair(p)
    t = fe3d_pair.fe3d_tables(ContactModel(pair, ContactSettings(slices=SLICES, stiffness="fe3d")))[0]
    return {"z_edges": np.asarray(t.z_edges_m, dtype=float) / float(pair.pinion.module_m), "z": int(p["z"]),
            "rim": float(p["sR"]), "G": {k: ns.profile_face_parts(t.cross_q[t.T + k])[1]
                                         for k in (1, 2) if k <= t.T}}


def residuals(x, gears: list[dict], k: int) -> np.ndarray:
    """The kernel's residuals (face_coupling.neighbour_image_kernel − G, over G's largest entry) of class ``k``
    with (a, b, c, w) = ``x`` on ``gears`` (:func:`face_parts`)."""
    from gearmod.compliance.face_coupling import neighbour_image_kernel, neighbour_kernel_sigma

    coeff = dict(zip("abcw", x, strict=True))
    out = [((neighbour_image_kernel(g["z_edges"], neighbour_kernel_sigma(coeff, g["z"], g["rim"]), coeff["w"])
             - g["G"][k])
            / np.abs(g["G"][k]).max()).ravel() for g in gears if k in g["G"]]
    return np.concatenate(out)


def summary(x, gears: list[dict], ids: list[str], k: int) -> dict:
    """rms and worst gear (id, largest relative residual) of class ``k`` on ``gears``."""
    worst = max((float(np.abs(residuals(x, [g], k)).max()), i) for g, i in zip(gears, ids, strict=True)
                if k in g["G"])
    return {"rms": float(np.sqrt(np.mean(residuals(x, gears, k) ** 2))), "worst": {"id": worst[1],
                                                                                  "max_rel": worst[0]}}


def main(argv=None) -> int:
    from scipy.optimize import least_squares

    from gearmod.compliance import face_coupling

    ap = argparse.ArgumentParser(prog=f"studies/{NAME}.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="store the block neighbour_kernel in "
                                                          "gearmod/compliance/data/face_coupling.json")
    args = ap.parse_args(argv)
    pop = s14.population()
    spur = [p for p in pop if not p.get("beta_deg") and p["half"] == "fit"]
    held = [p for p in pop if not p.get("beta_deg") and p["half"] == "held-out"]
    twins = [ns.twin_of(pop[i])[0] for i in TWIN_CHECK]
    fit, held_out, check = [face_parts(p) for p in spur], [face_parts(p) for p in held], [face_parts(p) for p in twins]
    fit_ids, held_ids = [s14.pop_id(p) for p in spur], [s14.pop_id(p) for p in held]
    check_ids = [f"{s14.pop_id(pop[i])} (spur twin)" for i in TWIN_CHECK]
    doc = {"source": f"studies/{NAME}.py",
           "form": "between slots d teeth apart: the face shape G[j, l] ~ g(z_l - z_j) + w [g(z_l + z_j) + "
                   "g(2b - z_l - z_j)], g a cell-averaged Gaussian of s.d. sigma, sigma/m_n = a + b min(s_R/m_n, 3) "
                   "+ c 18/z; class 1: |d| = 1, class 2: |d| >= 2 (gearmod.compliance.face_coupling."
                   "neighbour_image_kernel, slot_coupling_blocks; docs/theory.md#the-neighbour-teeth-along-the-face)",
           "fitted_on": f"the {len(fit)} spur gears of Study 14's fit half (their pinion tables at S = {SLICES})",
           "checked_on": f"the {len(held)} spur gears of the held-out half; the spur twins of Study 14's beta = 30 "
                         "deg gears " + ",".join(map(str, TWIN_CHECK)),
           "commit": git_commit(), "classes": {}}
    for k in (1, 2):
        r = least_squares(residuals, [1.6, 0.35, 0.5, 1.0], args=(fit, k))
        x = [float(v) for v in r.x]
        sig = [face_coupling.neighbour_kernel_sigma(dict(zip("abcw", x, strict=True)), g["z"], g["rim"])
               for g in fit + held_out + check]
        doc["classes"][str(k)] = {**dict(zip("abcw", x, strict=True)), "fit": summary(x, fit, fit_ids, k),
                                  "held_out": summary(x, held_out, held_ids, k),
                                  "check": summary(x, check, check_ids, k),
                                  "sigma_over_m_range": [min(sig), max(sig)],
                                  "tooth_offsets": "±1" if k == 1 else "|k| >= 2"}
        print(f"class {k}: " + ", ".join(f"{n} {v:.4f}" for n, v in zip("abcw", x, strict=True))
              + f"; fit rms {doc['classes'][str(k)]['fit']['rms']:.4f}, worst {doc['classes'][str(k)]['fit']['worst']}"
              + f"; held-out rms {doc['classes'][str(k)]['held_out']['rms']:.4f}, "
                f"worst {doc['classes'][str(k)]['held_out']['worst']}"
              + f"; twins rms {doc['classes'][str(k)]['check']['rms']:.4f}, "
                f"worst {doc['classes'][str(k)]['check']['worst']}", flush=True)
    old = face_coupling.data().get("neighbour_kernel") or {}
    doc["couplings"] = list(old.get("couplings", []))  # the switch and its reason are not the fit's: carried over
    doc.update({k: old[k] for k in ("enabled", "why_not_enabled") if k in old})
    doc["written_at"] = datetime.date.today().isoformat()
    if args.write:
        write_data_block(face_coupling.DATA_FILE, "neighbour_kernel", doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
