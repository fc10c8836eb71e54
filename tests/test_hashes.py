"""What every registered sampler delivers, hashed per mode and count regime: a change of
the samples (a refactoring that should not make one, or a bug) changes a hash.  After an
intended change: ``python scripts/sample_hashes.py --out tests/data/sample_hashes.json``
(the samples alone), and say why in the commit."""
import json
from pathlib import Path

import pytest
import sample_hashes

WANT = json.loads((Path(__file__).parent / "data" / "sample_hashes.json").read_text())


def test_every_entry_is_hashed():
    assert sorted(WANT) == sorted(name for name, *_ in sample_hashes.ENTRIES)


@pytest.mark.parametrize("name,desc,p,k", sample_hashes.ENTRIES, ids=[e[0] for e in sample_hashes.ENTRIES])
def test_samples_are_unchanged(name, desc, p, k):
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    assert sample_hashes.sample_hash(desc, p, k) == WANT[name]
