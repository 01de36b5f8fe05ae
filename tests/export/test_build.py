"""The generated code of every shipped scenario's controllers, in both precisions: it
compiles without a warning under gcc and clang (-std=c99 -Wall -Wextra -Werror -pedantic),
its test-vector program passes (natively, under AddressSanitizer + UBSan, and
cross-compiled for 32-bit ARM Linux under qemu-arm), and it cross-compiles for a
Cortex-M4F with the state size the generator computes."""

from __future__ import annotations

import pytest
from fj_export_helpers import SCENARIO_VARIANTS, need, prefix_of

from flexjoint.export import toolchain
from flexjoint.export.c import _default_ticks, generate_c, write_files
from flexjoint.export.vectors import scenario_recording
from flexjoint.scenarios import load

SANITIZE = [
    "-O1",
    "-g",
    "-fno-omit-frame-pointer",
    "-fsanitize=address,undefined",
    "-fno-sanitize-recover=all",
]


@pytest.fixture(scope="module")
def out_root(tmp_path_factory):
    return tmp_path_factory.mktemp("export_build")


def _export(root, scenario, variant, precision):
    sc = load(scenario)
    blocks, robot, rec = scenario_recording(sc, variant, ticks=_default_ticks(sc.n), excite=True)
    prefix = prefix_of(scenario, variant)
    gen = generate_c(blocks, robot, precision=precision, prefix=prefix, recording=rec)
    d = root / f"{scenario}.{variant}.{precision}"
    write_files(gen.files, d)
    return gen, d / f"{prefix}.c", d / f"{prefix}_test.c"


def _passes(result, what):
    assert result.returncode == 0, (
        f"{what}: exit {result.returncode}\n{result.stdout}{result.stderr}"
    )
    assert "PASS" in result.stdout, f"{what}: {result.stdout}"


@pytest.mark.parametrize(
    ("scenario", "variant"), SCENARIO_VARIANTS, ids=[f"{s}:{v}" for s, v in SCENARIO_VARIANTS]
)
def test_generated_code_builds_everywhere_and_its_test_vectors_pass(out_root, scenario, variant):
    for tool in (
        "gcc",
        "clang",
        "arm-linux-gnueabihf-gcc",
        "qemu-arm",
        "arm-none-eabi-gcc",
        "arm-none-eabi-size",
    ):
        need(tool)
    for precision in ("double", "float"):
        gen, src, test = _export(out_root, scenario, variant, precision)
        d = src.parent
        for cc in ("gcc", "clang"):
            exe = toolchain.compile_c(cc, [src, test], d / f"test_{cc}", ["-O2"])
            _passes(toolchain.run([exe]), f"{cc} {precision}")
        exe = toolchain.compile_c("gcc", [src, test], d / "test_sanitized", SANITIZE)
        r = toolchain.run([exe])
        _passes(r, f"sanitized {precision}")
        assert "runtime error" not in r.stderr and "Sanitizer" not in r.stderr, r.stderr
        exe = toolchain.compile_c(
            "arm-linux-gnueabihf-gcc", [src, test], d / "test_armhf", ["-O2", "-static"]
        )
        r = toolchain.run([toolchain.find("qemu-arm"), exe])
        _passes(r, f"qemu-arm {precision}")
        # armhf (AAPCS) lays the state out as the Cortex-M4F does
        assert f"state {gen.state_bytes} bytes" in r.stdout, r.stdout
        if precision == "float":
            sizes = toolchain.cortex_m4_sizes(src, d)
            assert 0 < sizes["text"] and sizes["data"] == 0 and sizes["bss"] == 0, sizes
            check = d / "state_size_check.c"
            check.write_text(
                f'#include "{src.name}"\n'.replace(".c", ".h")
                + f"typedef char state_size_is_{gen.state_bytes}"
                f"[(sizeof({gen.prefix}_state) == {gen.state_bytes}) ? 1 : -1];\n"
                f"int {gen.prefix}_check(void) {{ return (int)sizeof("
                f"state_size_is_{gen.state_bytes}); }}\n"
            )
            toolchain.compile_c(
                "arm-none-eabi-gcc",
                [check],
                d / "state_size_check.o",
                ["-c", *toolchain.CORTEX_M4F, f"-I{d}"],
            )
