"""Where a campaign's files live: a local directory, or any URL that pyarrow.fs opens.

A plain path is a local directory; ``file://``, ``s3://``, ``gs://``, ``hdfs://`` and the
other schemes of :func:`pyarrow.fs.FileSystem.from_uri` name directories on those file
systems, and any other fsspec URL (``memory://``, ``abfs://``, ...) is opened through
fsspec and pyarrow's FSSpecHandler. Every file is written under a temporary name beside its
final one and then moved there, so that a file under its final name is always whole (on
object stores the move is a copy and a delete, and the final name still appears only when
the copy is complete).

A :class:`Store` pickles as its URL, so Dask workers open the same directory themselves.
"""

import contextlib
import os
import uuid


def _fsspec(url, error):
    # A scheme pyarrow does not know natively, opened through fsspec (when installed) and
    # pyarrow's FSSpecHandler.
    from pyarrow import fs

    try:
        import fsspec
    except ImportError:
        raise ValueError(f"out {url}: not a directory pyarrow can open: {error}") from None
    try:
        filesystem, root = fsspec.core.url_to_fs(url)
    except (ValueError, ImportError, OSError) as exc:
        raise ValueError(f"out {url}: neither pyarrow nor fsspec can open it: {exc}") \
            from None
    return fs.PyFileSystem(fs.FSSpecHandler(filesystem)), root


class Store:
    """A campaign directory on a local or remote file system.

    Parameters
    ----------
    url : str or path
        A local directory or a URL that :func:`pyarrow.fs.FileSystem.from_uri` accepts.
    """

    def __init__(self, url):
        from pyarrow import fs

        self.url = str(url)
        if "://" in self.url:
            try:
                self.fs, root = fs.FileSystem.from_uri(self.url)
            except (ValueError, OSError) as exc:
                self.fs, root = _fsspec(self.url, exc)
        else:
            self.fs, root = fs.LocalFileSystem(), os.path.abspath(self.url)
        self.root = root.rstrip("/") or "/"

    def __reduce__(self):
        return (Store, (self.url,))

    def __str__(self):
        return self.url

    def path(self, name):
        """Full path of the file ``name`` in the directory, for the file system."""
        return f"{self.root}/{name}"

    def kind(self):
        """``"missing"``, ``"directory"`` or ``"file"``: what the URL names now."""
        from pyarrow import fs

        t = self.fs.get_file_info(self.root).type
        return {fs.FileType.NotFound: "missing", fs.FileType.Directory: "directory"}.get(
            t, "file")

    def names(self):
        """Base names of the files in the directory (empty when it does not exist)."""
        from pyarrow import fs

        if self.kind() != "directory":
            return []
        infos = self.fs.get_file_info(fs.FileSelector(self.root, recursive=False))
        return sorted(i.base_name for i in infos)

    def exists(self, name):
        from pyarrow import fs

        return self.fs.get_file_info(self.path(name)).type != fs.FileType.NotFound

    def mkdir(self):
        self.fs.create_dir(self.root, recursive=True)

    def read_text(self, name):
        with self.fs.open_input_stream(self.path(name)) as f:
            return f.read().decode()

    def _temporary(self, name):
        return self.path(f".{name}.{uuid.uuid4().hex[:12]}.part")

    def write_text(self, name, text):
        """Write a small text file atomically."""
        tmp = self._temporary(name)
        try:
            with self.fs.open_output_stream(tmp) as f:
                f.write(text.encode())
            self.fs.move(tmp, self.path(name))
        except BaseException:
            self._discard(tmp)
            raise

    def write_table(self, table, name, **options):
        """Write a pyarrow Table as Parquet atomically (``options`` go to write_table)."""
        import pyarrow.parquet as pq

        tmp = self._temporary(name)
        try:
            pq.write_table(table, tmp, filesystem=self.fs, **options)
            self.fs.move(tmp, self.path(name))
        except BaseException:
            self._discard(tmp)
            raise

    def parquet_rows(self, name):
        """Rows of a Parquet file, or None when it is missing or unreadable."""
        import pyarrow.parquet as pq

        try:
            with self.fs.open_input_file(self.path(name)) as f:
                return pq.read_metadata(f).num_rows
        except (OSError, ValueError):
            return None

    def read_table(self, name):
        import pyarrow.parquet as pq

        with self.fs.open_input_file(self.path(name)) as f:
            return pq.read_table(f)

    def remove(self, name):
        self._discard(self.path(name))

    def _discard(self, path):
        with contextlib.suppress(OSError):      # FileNotFoundError included
            self.fs.delete_file(path)
