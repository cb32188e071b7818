"""``register``: fit an accessory OBJ onto a face OBJ, write the fitted accessory and its binding."""

from __future__ import annotations

from pathlib import Path

import numpy as np

HELP = "fit an accessory mesh onto a face mesh (similarity + linear deformation) and save its binding"


def add_arguments(parser):
    parser.add_argument("--face", required=True, help="face mesh (OBJ)")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--accessory", help="accessory mesh (OBJ), roughly placed or with ST groups")
    source.add_argument("--default", choices=("beard", "moustache", "topknot", "eyebrows"),
                        help="make one of the default accessories for the face (facing +Z, +Y up) instead")
    parser.add_argument("--out", required=True, help="where to write the fitted accessory (OBJ)")
    parser.add_argument("--binding", help="where to write the binding (.json or .npz)")
    parser.add_argument("--st-group", action="append", default=[], metavar="NAME",
                        help="a group (OBJ g/o) present in both meshes; the centroids of its vertices on each "
                             "form one ST correspondence. Give 3 or more, or none to start from the current placement")
    parser.add_argument("--ld-group", action="append", default=[], metavar="NAME",
                        help="accessory group whose vertices are LD points (default: chosen by distance to the skin)")
    parser.add_argument("--rule", choices=("triangle", "vertex"), default="triangle",
                        help="binding rule: closest point on a triangle (default) or nearest face vertex (the paper's)")
    parser.add_argument("--conform", type=float, metavar="HEIGHT",
                        help="pull every LD point to this height above the skin (an accessory made for another "
                             "face); default: keep their heights")
    parser.add_argument("--no-refine", action="store_true",
                        help="skip fitting the similarity further (by default the contact fit runs when no ST "
                             "points are given)")
    parser.add_argument("--name", help="what the accessory is (eyebrows, moustache, beard, hair, glasses...): picks "
                                       "the contact fit and the motion; default: the accessory file's name")
    parser.add_argument("--motion", choices=("auto", "deform", "rigid"), default="auto",
                        help="deform with the face (hair, brows, beards) or move rigidly (glasses, hats); "
                             "auto: by the name, else by how much of it touches the skin")
    parser.add_argument("--accept-unconverged", action="store_true",
                        help="write the result even when the fit without ST points did not converge")
    parser.add_argument("--reference", help="an OBJ of the accessory where it should end up (same vertex order): "
                                            "report the distance to it")


def run(args) -> int:
    from ..accessories import group_vertices, register_accessory, st_pairs_from_groups
    from ..accessories.evaluation import point_errors
    from ..accessories.registration import RegistrationError
    from ..errors import InvalidInputError
    from ..files import check_outputs
    from ..mesh import read_obj, write_obj
    from .options import number

    number(args.conform, "--conform", 0.0)
    inputs = (args.face, args.accessory, args.reference)
    check_outputs({"--out": args.out, "--binding": args.binding}, inputs)
    face = read_obj(args.face)
    weights = {}
    st = ld = None
    if args.default:
        from ..accessories.default import DEFAULT_ACCESSORIES

        made = DEFAULT_ACCESSORIES[args.default](face)
        accessory, st, ld = made.mesh, (made.st_accessory, made.st_face), made.ld
        weights = {"ks": made.ks, "kb": made.kb, "conform": made.clearance}
    else:
        accessory = read_obj(args.accessory)
    if args.st_group:
        if len(args.st_group) < 3:
            raise InvalidInputError("give at least 3 --st-group names (or none)")
        st = st_pairs_from_groups(face, accessory, args.st_group)
    if args.ld_group:
        ld = np.unique(np.concatenate([group_vertices(accessory, n) for n in args.ld_group]))
    refine = False if args.no_refine else None
    if args.conform is not None:
        weights["conform"] = args.conform
    name = args.name or (args.default or Path(args.accessory).stem)
    reg = register_accessory(face, accessory, st=st, ld=ld, rule=args.rule, refine=refine, name=name,
                             motion=args.motion, **weights)
    if reg.report.get("converged") is False and not args.accept_unconverged:
        raise RegistrationError("the fit from the current placement did not converge: nothing written. Place the "
                                "accessory closer, give ST points (--st-group), or pass --accept-unconverged")
    write_obj(args.out, accessory, reg.vertices, inputs)
    if args.binding:
        reg.binding.save(args.binding, inputs)
    rep = reg.report
    angle = np.degrees(np.arccos(np.clip((np.trace(reg.similarity.rotation) - 1) / 2, -1, 1)))
    print(f"similarity: scale {reg.similarity.scale:.4f}, rotation {angle:.2f} deg, "
          f"translation {np.linalg.norm(reg.similarity.translation):.4f}")
    print(f"LD points: {rep['ld_points']}; LD pull to the face mean {rep['ld_pull_mean']:.5f} "
          f"max {rep['ld_pull_max']:.5f}; LD median height above the skin {rep['ld_height_median']:.5f}")
    print(fit_summary(rep))
    if args.reference:
        reference = read_obj(args.reference)
        if reference.n_vertices != accessory.n_vertices:
            raise InvalidInputError("the reference has a different vertex count from the accessory")
        err = point_errors(reg.vertices, reference.vertices)
        size = float(np.linalg.norm(np.ptp(face.vertices, axis=0)))
        print(f"fit error vs reference: mean {err['mean']:.5f} max {err['max']:.5f} "
              f"({100 * err['mean'] / size:.2f}% / {100 * err['max'] / size:.2f}% of the face's bounding-box diagonal)")
    print(f"wrote {args.out}" + (f" and {args.binding}" if args.binding else ""))
    return 0


def fit_summary(report: dict) -> str:
    """One line a user reads after registering: motion, contact-layer gap, penetration, convergence."""
    height = report.get("head_height") or 1.0
    line = (f"{report.get('motion', 'deform')}: contact-layer gap mean {report['gap_mean']:.5f} worst "
            f"{report['gap_worst']:.5f}, penetration {report['penetration']:.5f} "
            f"({100 * report['gap_mean'] / height:.2f}% / {100 * report['gap_worst'] / height:.2f}% / "
            f"{100 * report['penetration'] / height:.2f}% of the head's height)")
    if "converged" in report:
        line += "; fit converged" if report["converged"] else "; fit did NOT converge"
    return line
