#!/usr/bin/env python3
"""Turns an unpacked Debian linux-image package into what tools/vcan-vm boots.

Writes into OUT: vmlinux (the ELF inside the bzImage, which qemu boots directly through its PVH
note: no decompressor run under TCG, about 2.5 s saved per boot), modules/NAME.ko for the
requested modules and everything they depend on, and modules.order listing them so that each
comes after its dependencies. The package ships no modules.dep and the host need not have depmod,
so the dependencies are read from each module's own .modinfo "depends=" string.
"""
import argparse
import lzma
import pathlib
import shutil
import sys

XZ_MAGIC = b"\xfd7zXZ\x00"


def extract_vmlinux(bzimage: pathlib.Path, out: pathlib.Path) -> bool:
    data = bzimage.read_bytes()
    start = data.find(XZ_MAGIC)
    while start != -1:
        try:
            dec = lzma.LZMADecompressor(format=lzma.FORMAT_XZ)
            elf = dec.decompress(data[start:])
            if elf[:4] == b"\x7fELF":
                out.write_bytes(elf)
                return True
        except lzma.LZMAError:
            pass
        start = data.find(XZ_MAGIC, start + 1)
    return False


def module_name(path: pathlib.Path) -> str:
    name = path.name
    for suffix in (".ko.xz", ".ko"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
    # The kernel treats '-' and '_' alike in module names; depends= uses the file's spelling.
    return name.replace("-", "_")


def read_module(path: pathlib.Path) -> bytes:
    raw = path.read_bytes()
    if path.name.endswith(".xz"):
        return lzma.decompress(raw)
    return raw


def depends(blob: bytes) -> list:
    key = b"depends="
    i = blob.find(b"\x00" + key)
    if i == -1:
        return []
    end = blob.find(b"\x00", i + 1)
    value = blob[i + 1 + len(key) : end].decode()
    return [d.replace("-", "_") for d in value.split(",") if d]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True, help="folder the .deb was unpacked into")
    ap.add_argument("--out", required=True)
    ap.add_argument("modules", nargs="+")
    args = ap.parse_args()
    root = pathlib.Path(args.root)
    out = pathlib.Path(args.out)
    (out / "modules").mkdir(parents=True, exist_ok=True)

    kernels = sorted(root.glob("boot/vmlinuz-*"))
    if not kernels:
        print("prepare.py: no boot/vmlinuz-* in the package", file=sys.stderr)
        return 1
    shutil.copyfile(kernels[-1], out / "bzImage")
    if not extract_vmlinux(kernels[-1], out / "vmlinux"):
        # Still bootable, only slower: tools/vcan-vm falls back to the bzImage.
        print("prepare.py: no xz-compressed ELF in the bzImage; using the bzImage", file=sys.stderr)

    available = {}
    for path in root.glob("lib/modules/*/kernel/**/*.ko*"):
        available[module_name(path)] = path

    order = []
    visiting = set()

    def visit(name: str) -> None:
        if name in order:
            return
        if name in visiting:
            raise SystemExit(f"prepare.py: dependency cycle at {name}")
        if name not in available:
            raise SystemExit(f"prepare.py: module {name} is not in the package (built in?)")
        visiting.add(name)
        blob = read_module(available[name])
        for dep in depends(blob):
            visit(dep)
        visiting.discard(name)
        (out / "modules" / f"{name}.ko").write_bytes(blob)
        order.append(name)

    for m in args.modules:
        visit(m.replace("-", "_"))
    (out / "modules.order").write_text("\n".join(order) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
