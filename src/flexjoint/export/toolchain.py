"""The C compilers and tools that build and check the generated code: the host's gcc and
clang, the Cortex-M4F cross compiler (code and state sizes) and the 32-bit ARM Linux
cross compiler with qemu-arm (test vectors on ARM).  ``scripts/setup.sh`` installs them
(Debian packages in :data:`PACKAGES`)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

__all__ = [
    "PACKAGES",
    "STRICT",
    "CORTEX_M4F",
    "ToolMissing",
    "CompileError",
    "find",
    "compile_c",
    "run",
    "cortex_m4_sizes",
]

#: tool -> the Debian package that provides it
PACKAGES = {
    "gcc": "gcc",
    "g++": "g++",
    "clang": "clang",
    "arm-none-eabi-gcc": "gcc-arm-none-eabi",
    "arm-none-eabi-size": "binutils-arm-none-eabi",
    "arm-none-eabi-nm": "binutils-arm-none-eabi",
    "arm-linux-gnueabihf-gcc": "gcc-arm-linux-gnueabihf",
    "qemu-arm": "qemu-user",
}
#: the warnings the generated code is clean under
STRICT = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
#: the Cortex-M4F target (single-precision FPU, hard-float ABI)
CORTEX_M4F = ("-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-O2")


class ToolMissing(RuntimeError):
    """A compiler or emulator is not installed; the message says which package has it."""


class CompileError(RuntimeError):
    """The compiler rejected the generated code; the message holds its first lines."""


def find(tool: str) -> str:
    """Path of ``tool``; raises :class:`ToolMissing` naming the Debian package."""
    path = shutil.which(tool)
    if path is None:
        pkg = PACKAGES.get(tool, tool)
        raise ToolMissing(
            f"{tool}: not found, expected it installed (Debian package {pkg}; "
            f"scripts/setup.sh installs it: apt-get install {pkg})"
        )
    return path


def compile_c(
    cc: str,
    sources: Sequence[str | os.PathLike],
    out: str | os.PathLike,
    flags: Sequence[str] = (),
    libs: Sequence[str] = ("-lm",),
) -> Path:
    """Compile (and link, unless ``-c`` is in ``flags``) with the strict warnings."""
    cmd = [find(cc), *STRICT, *flags, *map(str, sources), "-o", str(out)]
    if "-c" not in flags:
        cmd += list(libs)
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        first = (r.stderr or r.stdout).strip().splitlines()[:12]
        raise CompileError(f"{cc} failed ({' '.join(cmd)}):\n" + "\n".join(first))
    return Path(out)


def run(cmd: Sequence[object], timeout: float = 120.0, env: dict | None = None):
    """Run a program; returns the CompletedProcess (text output)."""
    return subprocess.run(
        list(map(str, cmd)), capture_output=True, text=True, timeout=timeout, env=env
    )


def cortex_m4_sizes(
    c_file: str | os.PathLike, out_dir: str | os.PathLike, adapter: bool = False
) -> dict:
    """Code and data size [bytes] of the generated controller compiled for a Cortex-M4F
    (``arm-none-eabi-gcc`` with :data:`CORTEX_M4F`, ``arm-none-eabi-size``); without
    ``adapter`` the simulator adapter is left out (``-DFLEXJOINT_NO_SIM_ADAPTER``), as on
    a microcontroller.  Returns ``{"text", "data", "bss"}``."""
    c_file = Path(c_file)
    obj = Path(out_dir) / (c_file.stem + ("_sim" if adapter else "") + ".m4.o")
    flags = ["-c", *CORTEX_M4F] + ([] if adapter else ["-DFLEXJOINT_NO_SIM_ADAPTER"])
    compile_c("arm-none-eabi-gcc", [c_file], obj, flags)
    r = run([find("arm-none-eabi-size"), str(obj)])
    m = re.search(r"^\s*(\d+)\s+(\d+)\s+(\d+)\s", r.stdout, re.M)
    if r.returncode != 0 or m is None:
        raise CompileError(f"arm-none-eabi-size failed: {r.stderr.strip() or r.stdout.strip()}")
    return {"text": int(m.group(1)), "data": int(m.group(2)), "bss": int(m.group(3))}
