"""`demcal export`: a calibrated member as MercuryDPM C++ species and a LIGGGHTS fragment."""

from __future__ import annotations

import argparse
from pathlib import Path

CHOICES = {
    "both": ("mercurydpm", "liggghts"),
    "mercurydpm": ("mercurydpm",),
    "liggghts": ("liggghts",),
}


def cmd_export(args) -> int:
    from demcal.export import export_texts, read_member, write_exports

    member = read_member(args.calibrated, args.member, args.material, args.adhesion_mass)
    texts = export_texts(member, CHOICES[args.format])
    for path in write_exports(texts, args.out):
        print(path)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "export",
        help="write a calibrated parameter set as MercuryDPM C++ and a LIGGGHTS input fragment",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument(
        "--calibrated", required=True, type=Path, help="results/<material>/calibrated.yaml"
    )
    p.add_argument("--member", help="family member id (default: the recommended member)")
    p.add_argument("--format", choices=tuple(CHOICES), default="both")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument(
        "--material",
        type=Path,
        help="material YAML, for a calibrated.yaml without a contact block (law linear)",
    )
    p.add_argument(
        "--adhesion-mass",
        help="m_a of F_max = Bo g m_a with --material (mercurydpm or d50_particle; default "
        "mercurydpm)",
    )
    p.set_defaults(func=cmd_export)
