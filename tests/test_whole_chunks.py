"""Dense datasets written whole chunk by whole chunk, compressed in threads: the bytes
HDF5 itself would have stored, and the fallback for other filter pipelines."""

import h5py
import numpy as np

from vhip_jax.sweep.whole_chunks import write_whole_chunks

SHAPE, CHUNKS = (23, 1, 37, 2), (5, 1, 37, 2)  # an edge chunk of 3 rows


def _values(rng):
    return {
        "offset": rng.normal(size=SHAPE),  # float64: shuffled by byte significance
        "outcome": rng.integers(-1, 9, SHAPE).astype("i1"),
        "region": rng.random(SHAPE) < 0.3,  # bool, stored as uint8
    }


def _create(f, values, **filters):
    dtypes = {"offset": "f8", "outcome": "i1", "region": "u1"}
    fills = {"offset": np.nan, "outcome": -1, "region": 0}  # as a result file's
    return {
        name: f.create_dataset(
            name, SHAPE, dtypes[name], chunks=CHUNKS, fillvalue=fills[name], **filters
        )
        for name in values
    }


def test_the_chunks_are_the_bytes_hdf5_stores_and_read_back_as_written(tmp_path):
    values = _values(np.random.default_rng(3))
    gzip = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
    with (
        h5py.File(tmp_path / "ours.h5", "w") as ours,
        h5py.File(tmp_path / "h5py.h5", "w") as theirs,
    ):
        mine = _create(ours, values, **gzip)
        write_whole_chunks(mine, lambda box: {n: v[box] for n, v in values.items()}, workers=2)
        reference = _create(theirs, values, **gzip)
        for name, array in values.items():
            reference[name][...] = array
        for name, array in values.items():
            np.testing.assert_array_equal(mine[name][()], array.astype(mine[name].dtype))
            for box in reference[name].iter_chunks():
                offset = tuple(s.start for s in box)
                assert mine[name].id.read_direct_chunk(offset) == reference[
                    name
                ].id.read_direct_chunk(offset)


def test_a_dataset_with_other_filters_is_written_through_h5py(tmp_path):
    values = _values(np.random.default_rng(4))
    with h5py.File(tmp_path / "plain.h5", "w") as f:
        datasets = _create(f, values, compression="lzf")  # not shuffle + gzip
        calls = []

        def values_of(box):
            calls.append(box)
            return {n: v[box] for n, v in values.items()}

        write_whole_chunks(datasets, values_of, workers=1)
        assert len(calls) == 5  # each chunk computed once
        for name, array in values.items():
            np.testing.assert_array_equal(datasets[name][()], array.astype(datasets[name].dtype))
