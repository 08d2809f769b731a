"""JSON objects written atomically read back, and the errors that name what is wrong."""

from __future__ import annotations

import pytest

from tsrrlca.atomic import atomic_write_json, read_json_object
from tsrrlca.errors import TsrrlcaError


def test_an_object_written_atomically_reads_back(tmp_path) -> None:
    path = atomic_write_json(tmp_path / "a.json", {"x": [1, 2.5], "y": None})
    assert read_json_object(path) == {"x": [1, 2.5], "y": None}
    assert not list(tmp_path.glob("*.part"))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (None, r"a\.json: cannot read the results \("),
        ('{"x": 1,\n', r"a\.json: not JSON \(line 2: "),
        ("[1, 2]", r"a\.json: expected a JSON object"),
    ],
)
def test_what_is_wrong_is_named(tmp_path, text: str | None, message: str) -> None:
    path = tmp_path / "a.json"
    if text is not None:
        path.write_text(text)
    with pytest.raises(TsrrlcaError, match=message):
        read_json_object(path, "the results")
