#!/usr/bin/env python3
"""What takes a wasm module's code: function bodies' bytes by crate.

Usage: scripts/wasm-code-by-crate.py MODULE.wasm [TOP [DEPTH]]

Reads the code section and the `name` section's function names, so give it
the module cargo writes (target/wasm32-unknown-unknown/web/recna_viewer.wasm),
before wasm-bindgen and wasm-opt strip the names. Each function counts for
the first path segment of its legacy-mangled name, or the first crate root of
a v0-mangled one (the precompiled std's); a trait impl `<T as Trait>::f`
counts for the crate of T (`T` itself where T is a bare type parameter, as in
`<&T as Debug>`; other self types, such as `dyn Trait`, slices and tuples,
give groups named by their first word); an unmangled name (C code,
wasm-bindgen's shims) counts as itself. With DEPTH > 1, legacy-mangled names
other than trait impls are grouped by their first DEPTH path segments instead (`naga::front::wgsl` at
3). Prints the code's and the data section's bytes, then the TOP (default 20)
groups by bytes.
"""
import collections
import re
import sys


def leb(b, i):
    """An unsigned LEB128 at b[i]: (value, next index)."""
    value = shift = 0
    while True:
        byte = b[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, i


def skip_limits(b, j):
    flags, j = leb(b, j)
    _, j = leb(b, j)
    if flags & 1:
        _, j = leb(b, j)
    return j


def sections(data):
    """Function body sizes, the data section's size, names by function index."""
    imported, bodies, names, data_bytes = 0, [], {}, 0
    i = 8
    while i < len(data):
        sid = data[i]
        size, i = leb(data, i + 1)
        end = i + size
        if end > len(data):
            raise ValueError(f"section {sid} runs past the end of the file")
        if sid == 2:  # imports: function imports come first in the index space
            count, j = leb(data, i)
            for _ in range(count):
                for _ in range(2):  # module and field names
                    n, j = leb(data, j)
                    j += n
                kind = data[j]
                j += 1
                if kind == 0:
                    _, j = leb(data, j)
                    imported += 1
                elif kind == 1:
                    j = skip_limits(data, j + 1)
                elif kind == 2:
                    j = skip_limits(data, j)
                elif kind == 3:
                    j += 2
                elif kind == 4:  # a tag (exception handling): attribute, type index
                    _, j = leb(data, j + 1)
                else:
                    raise ValueError(f"import kind {kind} not known")
        elif sid == 10:
            count, j = leb(data, i)
            for _ in range(count):
                n, j = leb(data, j)
                bodies.append(n)
                j += n
                if j > end:
                    raise ValueError("a function body runs past the code section")
        elif sid == 11:
            data_bytes = size
        elif sid == 0:
            n, j = leb(data, i)
            if data[j : j + n] == b"name":
                j += n
                while j < end:
                    sub = data[j]
                    sub_size, j = leb(data, j + 1)
                    if sub == 1:
                        count, k = leb(data, j)
                        for _ in range(count):
                            index, k = leb(data, k)
                            n, k = leb(data, k)
                            names[index] = data[k : k + n].decode("utf-8", "replace")
                            k += n
                    j += sub_size
        i = end
    return imported, bodies, data_bytes, names


def crate_of(name, depth=1):
    """The group a mangled function name belongs to, as the module doc says."""
    if name.startswith("_R"):  # v0 mangling (the precompiled std's): the first crate root
        m = re.search(r"C(?:s[0-9A-Za-z]*_)?(\d+)", name[2:])
        if m:
            start = m.end() + 2
            return name[start : start + int(m.group(1))]
        return "(other)"
    if not name.startswith("_ZN"):
        return name or "(no name)"
    rest, segs, p = name[3:], [], 0
    while p < len(rest) and rest[p].isdigit():
        q = p
        while q < len(rest) and rest[q].isdigit():
            q += 1
        n = int(rest[p:q])
        segs.append(rest[q : q + n])
        p = q + n
    if not segs:
        return "(other)"
    first = segs[0].lstrip("_")
    if first.startswith("$LT$"):
        inner = re.split(r"\$u20\$as\$u20\$|\$GT\$", first[4:])[0]
        inner = inner.replace("$RF$", "").replace("$BP$", "").replace("mut$u20$", "").replace("const$u20$", "")
        first = re.split(r"\.\.|\$LT\$", inner)[0] or "(other)"
        return first
    if depth > 1:
        return "::".join([first] + [seg for seg in segs[1:depth] if not re.fullmatch(r"h[0-9a-f]{16}", seg)])
    return first


def main():
    usage = __doc__.strip().splitlines()[2]
    if len(sys.argv) not in (2, 3, 4):
        sys.exit(usage)
    path = sys.argv[1]
    try:
        top = int(sys.argv[2]) if len(sys.argv) > 2 else 20
        depth = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    except ValueError:
        sys.exit(f"TOP and DEPTH are whole numbers\n{usage}")
    if top < 1 or depth < 1:
        sys.exit(f"TOP and DEPTH are at least 1\n{usage}")
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        sys.exit(f"{path}: {e.strerror}")
    if len(data) < 8 or data[:4] != b"\0asm":
        sys.exit(f"{path}: not a wasm module (no \\0asm magic)")
    if data[4:8] != b"\1\0\0\0":
        sys.exit(f"{path}: wasm binary version {int.from_bytes(data[4:8], 'little')}, not 1")
    try:
        imported, bodies, data_bytes, names = sections(data)
    except (IndexError, ValueError) as e:
        sys.exit(f"{path}: a malformed module ({e})")
    if not names:
        sys.exit(f"{path}: no function names (a module after wasm-bindgen or wasm-opt has none)")
    by_crate = collections.Counter()
    for k, size in enumerate(bodies):
        by_crate[crate_of(names.get(imported + k, ""), depth)] += size
    code = sum(bodies)
    print(f"{path}: code {code} bytes in {len(bodies)} functions; data section {data_bytes} bytes")
    for crate, size in by_crate.most_common(top):
        print(f"{size:9d} {100 * size / code:5.1f} % {crate}")


if __name__ == "__main__":
    main()
