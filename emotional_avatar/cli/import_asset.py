"""``import-asset``: put a MakeHuman asset (.obj + .mhclo, + .mhmat) on a face: exactly on MakeHuman topology,
by registration elsewhere; write the fitted accessory and its binding."""

from __future__ import annotations

from pathlib import Path

HELP = "import a MakeHuman asset (.mhclo + .obj): exact on MakeHuman-topology faces, registered on others"


def add_arguments(parser):
    parser.add_argument("--face", required=True, help="face mesh (OBJ), facing +Z with +Y up")
    parser.add_argument("--asset", required=True, help="the asset's .mhclo (or its .obj; the other files beside it)")
    parser.add_argument("--out", required=True, help="where to write the fitted accessory (OBJ)")
    parser.add_argument("--binding", help="where to write the binding (.json or .npz)")
    parser.add_argument("--base", help="MakeHuman base mesh base.obj (default: the one set-up fetched)")
    parser.add_argument("--motion", choices=("auto", "deform", "rigid"), default="auto",
                        help="deform with the face (hair, brows) or move rigidly (glasses, hats); auto: by the asset")
    parser.add_argument("--accept-unconverged", action="store_true",
                        help="write the result even when the registration on a foreign face did not converge")


def run(args) -> int:
    from ..accessories.makehuman import fit_asset, makehuman_index, read_asset
    from ..accessories.registration import RegistrationError
    from ..assets.paths import data_dir, require_file
    from ..files import check_outputs
    from ..mesh import read_obj, write_obj
    from .register import fit_summary

    base_path = require_file(Path(args.base) if args.base else data_dir() / "makehuman" / "base.obj",
                             "MakeHuman base mesh")
    inputs = (args.face, args.asset, str(base_path))
    check_outputs({"--out": args.out, "--binding": args.binding}, inputs)
    face = read_obj(args.face)
    asset = read_asset(args.asset)
    base = read_obj(base_path)
    index = makehuman_index(face, base_path, data_dir() / "avatar" / "default_head.npz")
    reg = fit_asset(face, asset, base, index, motion=args.motion)
    if reg.report.get("converged") is False and not args.accept_unconverged:
        raise RegistrationError("the registration on this face did not converge: nothing written "
                                "(pass --accept-unconverged to write it anyway)")
    write_obj(args.out, asset.mesh, reg.vertices, inputs)
    if args.binding:
        reg.binding.save(args.binding, inputs)
    how = ("placed exactly by its .mhclo (MakeHuman topology)" if reg.report["placement"] == "mhclo"
           else "registered (not MakeHuman topology)")
    print(f"{asset.name} ({asset.kind}, {asset.mesh.n_vertices} vertices): {how}")
    print(fit_summary(reg.report))
    print(f"wrote {args.out}" + (f" and {args.binding}" if args.binding else ""))
    return 0
