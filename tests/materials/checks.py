"""What a bad material file must give: one ConfigError line naming the file, the key and what
is allowed (shared by the materials' bad-input tests)."""

import pytest

from demcal.errors import ConfigError
from demcal.materials import load_material


def assert_one_line_error(path, key: str, allowed: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_material(path)
    err, text = info.value, str(info.value)
    assert (err.key, err.file) == (key, str(path))
    assert allowed in err.allowed
    assert text.startswith(f"{path}: key '{key}' has value ") and "\n" not in text
