"""Embedded target: the float code of Kim & Chung's 3-2 order DOB (the kim2014-testbed
controller) cross-compiled for a Cortex-M4F with the issue's command fits in 1 KiB of
code and 64 B of state; every other shipped controller cross-compiles too (sizes listed
in docs/export.md)."""

from __future__ import annotations

from fj_export_helpers import need

from flexjoint.export import toolchain
from flexjoint.export.c import _default_ticks, generate_c, write_files
from flexjoint.export.vectors import scenario_recording
from flexjoint.scenarios import load


def test_kim_3_2_dob_fits_the_cortex_m4f_targets(tmp_path):
    for tool in ("arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm"):
        need(tool)
    sc = load("kim2014-testbed")
    blocks, robot, rec = scenario_recording(sc, "dob", ticks=_default_ticks(1), excite=True)
    gen = generate_c(blocks, robot, precision="float", prefix="kim32", recording=rec)
    write_files(gen.files, tmp_path)
    assert toolchain.CORTEX_M4F == (
        "-mcpu=cortex-m4",
        "-mfpu=fpv4-sp-d16",
        "-mfloat-abi=hard",
        "-O2",
    )
    core = toolchain.cortex_m4_sizes(tmp_path / "kim32.c", tmp_path)
    with_adapter = toolchain.cortex_m4_sizes(tmp_path / "kim32.c", tmp_path, adapter=True)
    print(
        f"kim32 float on Cortex-M4F: text {core['text']} B ({with_adapter['text']} B with "
        f"the simulator adapter), state {gen.state_bytes} B"
    )
    assert core["text"] <= 1024 and core["data"] == 0 and core["bss"] == 0
    assert gen.state_bytes <= 64
    assert with_adapter["text"] > core["text"]  # the adapter is left out on the target
    # no double-precision arithmetic on the single-precision FPU (soft-float helpers)
    obj = tmp_path / "kim32.m4.o"
    r = toolchain.run([toolchain.find("arm-none-eabi-nm"), obj])
    assert r.returncode == 0 and "__aeabi_d" not in r.stdout, r.stdout
