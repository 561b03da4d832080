"""What the bench/ scripts share: a run folder's CSV, plain or compressed (`NAME.csv.gz`, as the
committed runs keep their per-evaluation files)."""
import gzip
import os


def read(path):
    """The text of `path`, or of `path.gz`; None if neither exists."""
    if os.path.exists(path):
        return open(path, newline="").read()
    if os.path.exists(path + ".gz"):
        return gzip.open(path + ".gz", "rt", newline="").read()
    return None
