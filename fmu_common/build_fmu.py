#!/usr/bin/env python3
"""Builds one FMU folder (model.yaml + C sources) into OUTDIR/<identifier>.fmu.

usage: build_fmu.py FOLDER --out OUTDIR [--build-dir DIR] [--markdown FILE]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from generate import header, markdown_table, model_description, source  # noqa: E402
from model_table import TableError, load_table  # noqa: E402

COMMON = Path(__file__).resolve().parent
GLUE_FILES = ["fmu_glue.c", "fmu_glue.h", "fmu_types.h"]
FMI_HEADERS = ["fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"]
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror", "-Wshadow",
          "-Wstrict-prototypes", "-Wmissing-prototypes"]
ZIP_DATE = (2020, 1, 1, 0, 0, 0)  # fixed, so the same sources give the same archive


def fmi_header_dir() -> Path:
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def _run(command: list[str]) -> None:
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        sys.stderr.write(" ".join(command) + "\n" + result.stdout + result.stderr)
        raise SystemExit(f"build_fmu: command failed with exit code {result.returncode}")


def build(folder: Path, out_dir: Path, build_root: Path) -> Path:
    table = load_table(folder)
    work = build_root / table.identifier
    work.mkdir(parents=True, exist_ok=True)
    _write_if_changed(work / "fmu_variables.h", header(table))
    _write_if_changed(work / "fmu_variables.c", source(table))

    model_sources = [(folder / name).resolve() for name in table.sources]
    for path in model_sources:
        if not path.is_file():
            raise SystemExit(f"build_fmu: {table.path}: source {path.name!r} not found in {folder}")
    # Sources may live in sibling folders (code shared by several FMUs); their headers come along.
    source_dirs = sorted({folder, *(path.parent for path in model_sources)})
    model_headers = sorted(h for d in source_dirs for h in d.glob("*.h"))
    c_sources = [COMMON / "fmu_glue.c", work / "fmu_variables.c", *model_sources]
    includes = ["-I", str(work), *(f"-I{d}" for d in source_dirs), "-I", str(COMMON), "-I", str(fmi_header_dir())]
    objects = []
    for c_file in c_sources:
        obj = work / (c_file.stem + ".o")
        _run(["gcc", *CFLAGS, *table.cflags, *includes, "-c", str(c_file), "-o", str(obj)])
        objects.append(str(obj))
    exports = work / "exports.map"
    _write_if_changed(exports, "{ global: fmi2*; local: *; };\n")
    shared_object = work / f"{table.identifier}.so"
    _run(["gcc", "-shared", "-o", str(shared_object), *objects, *table.link, "-lm",
          "-Wl,--exclude-libs,ALL", f"-Wl,--version-script={exports}", "-Wl,-z,defs"])

    # sources/ holds everything `fmpy compile` needs to rebuild the binary on another platform.
    source_members: dict[str, Path] = {}
    for path in [*(COMMON / f for f in GLUE_FILES), work / "fmu_variables.h", work / "fmu_variables.c",
                 *model_sources, *model_headers, folder / "model.yaml",
                 *(fmi_header_dir() / h for h in FMI_HEADERS)]:
        source_members[path.name] = path
    xml = model_description(table, [n for n in source_members if n.endswith(".c")])
    _write_if_changed(work / "modelDescription.xml", xml)

    out_dir.mkdir(parents=True, exist_ok=True)
    fmu_path = out_dir / f"{table.identifier}.fmu"
    members = {"modelDescription.xml": work / "modelDescription.xml",
               f"binaries/linux64/{table.identifier}.so": shared_object}
    members.update({f"sources/{name}": path for name, path in source_members.items()})
    temporary = fmu_path.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(temporary, "w", zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(members):
            info = zipfile.ZipInfo(name, ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, members[name].read_bytes())
    temporary.replace(fmu_path)
    return fmu_path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", type=Path)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--build-dir", type=Path, default=Path("build/fmus"))
    parser.add_argument("--markdown", type=Path, help="also write the port and parameter table here")
    args = parser.parse_args()
    try:
        fmu = build(args.folder.resolve(), args.out, args.build_dir)
        if args.markdown:
            args.markdown.parent.mkdir(parents=True, exist_ok=True)
            _write_if_changed(args.markdown, markdown_table(load_table(args.folder.resolve())))
    except TableError as exc:
        print(f"build_fmu: {exc}", file=sys.stderr)
        return 1
    print(f"built {fmu}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
