"""flexjoint._io: an error while writing names the file asked for, never the temporary
file beside it; read_toml refuses, in one line, bytes that are not UTF-8 and nesting
deeper than MAX_TOML_DEPTH (exactly that depth is read)."""

import os

import pytest

from flexjoint._io import MAX_TOML_DEPTH, TomlInputError, atomic_write, read_toml


def test_a_failed_write_names_the_target_not_the_temporary_file(tmp_path):
    target = tmp_path / "missing-folder" / "results.parquet"

    def write(tmp):
        with open(tmp, "w") as f:  # the folder does not exist: FileNotFoundError
            f.write("x")

    with pytest.raises(OSError) as e:
        atomic_write(target, write)
    assert e.value.filename == str(target), e.value
    assert ".tmp" not in str(e.value) and e.value.strerror, e.value
    assert not target.parent.exists()


def test_other_errors_pass_unchanged(tmp_path):
    def write(tmp):
        raise ValueError("bad content")

    with pytest.raises(ValueError, match="^bad content$"):
        atomic_write(tmp_path / "f.txt", write)
    assert os.listdir(tmp_path) == []  # the temporary file is gone


def _nested(depth):
    # depth levels in all: the top-level table, then arrays
    return "x = " + "[" * (depth - 1) + "1" + "]" * (depth - 1) + "\n"


def test_nesting_at_the_limit_is_read_and_one_more_is_refused(tmp_path):
    p = tmp_path / "d.toml"
    p.write_text(_nested(MAX_TOML_DEPTH))
    assert read_toml(p)["x"] is not None
    p.write_text(_nested(MAX_TOML_DEPTH + 1))
    with pytest.raises(TomlInputError) as e:
        read_toml(p)
    assert e.value.where == "(nesting)" and e.value.expected == f"at most {MAX_TOML_DEPTH} levels"


def test_not_utf8_names_the_offset(tmp_path):
    p = tmp_path / "b.toml"
    p.write_bytes(b'title = "ok"\nname = "\xc3("\n')
    with pytest.raises(TomlInputError) as e:
        read_toml(p)
    assert (
        str(e.value) == "(encoding): byte 0xc3 at offset 21, not UTF-8, expected a UTF-8 text file"
    )
