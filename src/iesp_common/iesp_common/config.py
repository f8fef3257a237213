"""Where a package's YAML files are: its source tree's config/ when run from src/, else the
installed share/<package>/config (ament index)."""
import functools
import importlib
import pickle
from pathlib import Path


def config_file(package: str, name: str) -> Path:
    """Path of ``config/<name>`` of ``package`` (the file need not exist)."""
    source = Path(importlib.import_module(package).__file__).resolve().parents[1] / "config" / name
    if source.parent.is_dir():
        return source
    from ament_index_python.packages import get_package_share_directory  # installed: ROS is there
    return Path(get_package_share_directory(package)) / "config" / name


#: the largest YAML file read (bytes): a config or scenario file is a few KiB
MAX_YAML_BYTES = 1 << 20
#: at most this many alias uses (``*name``) in one file
MAX_YAML_ALIASES = 100
#: at most this many nodes after the aliases are expanded (a "billion laughs" file is 2 KB of
#: nested aliases that expand to 10**9 nodes; every reader of the data walks the expansion)
MAX_YAML_EXPANDED_NODES = 100_000
#: characters of a value quoted in an error message
EXCERPT_CHARS = 60


def excerpt(value, limit: int = EXCERPT_CHARS) -> str:
    """``repr(value)`` for an error message, cut to about ``limit`` characters: a long string as its
    first ``limit`` characters and ``... (N characters)``, a container with its inner items elided
    (never built whole: an expanded YAML value can be huge)."""
    if isinstance(value, str) and len(value) > limit:
        return f"{value[:limit]!r}... ({len(value)} characters)"
    text = _EXCERPT_REPR.repr(value)
    return text if len(text) <= limit + 5 else f"{text[:limit]}..."


def _excerpt_repr():
    import reprlib
    r = reprlib.Repr()
    r.maxlevel, r.maxlist, r.maxtuple, r.maxdict, r.maxset = 2, 4, 4, 3, 4
    r.maxstring = r.maxother = r.maxlong = EXCERPT_CHARS
    return r


_EXCERPT_REPR = _excerpt_repr()


class YamlLimitError(ValueError):
    """A YAML file beyond one of the limits above (raised while constructing its data)."""


@functools.lru_cache(maxsize=None)
def _limited_loader():
    """A safe loader class (libyaml's CSafeLoader where PyYAML has it) that refuses a document
    whose aliases are used more than MAX_YAML_ALIASES times, expand to more than
    MAX_YAML_EXPANDED_NODES nodes, or refer to themselves."""
    import yaml
    from yaml.nodes import CollectionNode, MappingNode

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

    class LimitedSafeLoader(base):
        def __init__(self, stream):
            super().__init__(stream)
            self._aliases = 0
            self._expanded = 0
            self._sizes = {}

        def _size(self, node) -> int:
            """Nodes in ``node``'s expansion (memoised on identity; a cycle is refused)."""
            key = id(node)
            size = self._sizes.get(key)
            if size is None:
                self._sizes[key] = -1   # in progress
                size = 1
                if isinstance(node, MappingNode):
                    size += sum(self._size(k) + self._size(v) for k, v in node.value)
                elif isinstance(node, CollectionNode):
                    size += sum(self._size(c) for c in node.value)
                self._sizes[key] = size
            elif size < 0:
                raise YamlLimitError("an alias refers to the node that contains it (a recursive structure)")
            return size

        def construct_document(self, node):
            self._expanded = self._size(node)
            if self._expanded > MAX_YAML_EXPANDED_NODES:
                raise YamlLimitError(f"its aliases expand to {self._expanded} nodes (at most "
                                     f"{MAX_YAML_EXPANDED_NODES})")
            return super().construct_document(node)

        def construct_object(self, node, deep=False):
            if node in self.constructed_objects:   # a second use of an anchored node: an alias
                self._aliases += 1
                if self._aliases > MAX_YAML_ALIASES:
                    raise YamlLimitError(f"more than {MAX_YAML_ALIASES} aliases ('*name')")
            try:
                return super().construct_object(node, deep)
            except YamlLimitError:
                raise
            except (ValueError, LookupError, TypeError, AttributeError, OverflowError) as e:
                # PyYAML's constructors let these out for a value they cannot make: an impossible
                # date (2020-13-45), an integer of more than 4300 digits (Python's str limit), an
                # explicit tag on a value not of its type (!!int x, !!bool x, !!float '', !!timestamp x)
                raise yaml.constructor.ConstructorError(
                    None, None, f"cannot make a value of {excerpt(node.value) if isinstance(node.value, str) else 'a node'}"
                    f" ({node.tag}): {type(e).__name__}: {e}", node.start_mark) from None

    return LimitedSafeLoader


def read_yaml(path, error=ValueError) -> dict:
    """The mapping in a YAML file; ``error`` (a ValueError subclass) naming the file if it cannot be
    read, is larger than MAX_YAML_BYTES, is not UTF-8, or breaks a rule of :func:`read_yaml_text`.

    Parsed by libyaml where PyYAML has it (``CSafeLoader``: the same safe types, about 8 times
    faster than the pure-Python parser; an in-process run reads five of these files, and the pure
    parser took about 3 % of its time)."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_YAML_BYTES + 1)
    except OSError as e:
        raise error(f"{path}: cannot read: {e.strerror or e}") from None
    if len(raw) > MAX_YAML_BYTES:
        raise error(f"{path}: larger than {MAX_YAML_BYTES} bytes (1 MiB): not a config or scenario file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{path}: not UTF-8 text: byte 0x{raw[e.start]:02x} at offset {e.start} ({e.reason})") from None
    return read_yaml_text(text, path, error)


def merge_yaml(files, error=ValueError) -> dict:
    """The mappings of YAML ``files`` merged block by block in order: a top-level block of a later
    file replaces the same block of an earlier one (a controller's calibration files)."""
    merged: dict = {}
    for f in files:
        merged.update(read_yaml(f, error))
    return merged


def read_yaml_text(text, source, error=ValueError) -> dict:
    """The mapping in YAML ``text`` (from ``source``, which the error names: a file, or a bag's
    embedded document); ``error`` if the text is larger than MAX_YAML_BYTES (UTF-8), is not YAML,
    overuses aliases (see ``_limited_loader``), nests too deeply, or is not a mapping at the top."""
    import yaml
    if not isinstance(text, str):
        raise error(f"{source}: not YAML text but {type(text).__name__}")
    if len(text) > MAX_YAML_BYTES or len(text.encode("utf-8", "surrogatepass")) > MAX_YAML_BYTES:
        raise error(f"{source}: larger than {MAX_YAML_BYTES} bytes (1 MiB): not a config or scenario file")
    hit = _PARSED.get(text)
    if hit is not None:
        return pickle.loads(hit)        # a fresh copy: callers may change what they get
    try:
        data = yaml.load(text, Loader=_limited_loader())
    except yaml.YAMLError as e:
        raise error(f"{source}: not valid YAML: {e}") from None
    except YamlLimitError as e:
        raise error(f"{source}: refused: {e}") from None
    except RecursionError:
        raise error(f"{source}: refused: nested too deeply") from None
    if not isinstance(data, dict):
        raise error(f"{source}: the top level must be a mapping, not {type(data).__name__}")
    if len(_PARSED) >= PARSED_CACHE_MAX:
        _PARSED.clear()
    _PARSED[text] = pickle.dumps(data, pickle.HIGHEST_PROTOCOL)
    return data


#: the most YAML texts whose parse is remembered (by text; a run reads the same five config
#: files every time, and parsing them took about a tenth of a short in-process run)
PARSED_CACHE_MAX = 64
_PARSED: dict = {}
