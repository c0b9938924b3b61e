#!/usr/bin/env python3
"""Writes rosidl-style DDS IDL (idl/<pkg>/msg/dds_/<Name>_.idl) from the ROS 2 .msg files next to it, and
(idl/<pkg>/srv/dds_/<Name>_.idl, structs <Name>_Request_ and <Name>_Response_) from the .srv files.

The .msg files are the single source of truth; the IDL is committed (fastddsgen and Cyclone's idlc read
it) and `--check` (run by ctest) fails when it is out of date, or when an ament CMakeLists.txt.ros2 misses
one of its package's .msg files. Usage, from anywhere:
  idl/msg2idl.py          # rewrite every .idl under idl/
  idl/msg2idl.py --check  # exit 1 and name the stale files

The output follows rosidl_generator_dds_idl: `module pkg { module msg { module dds_ { struct Name_` so
the DDS type name is ROS 2's (`sensor_msgs::msg::dds_::Imu_`), constants in `module Name_Constants`; a
service is `module pkg { module srv { module dds_ { struct Name_Request_ ... struct Name_Response_`, each
part with its own `Name_Request_Constants` / `Name_Response_Constants`. A struct without fields (a .msg of
constants only, an empty request) gets rosidl's `uint8 structure_needs_at_least_one_member` (IDL structs
cannot be empty; the wire then carries that one octet, as ROS 2's does).
Member names are the .msg names without rosidl's trailing underscore (the wire does not carry names).
Structs carry no extensibility annotation: final, XCDR1, like ROS 2 on the wire.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent
IDL_ROOTS = [ROOT, ROOT / "humble"]  # humble/ holds the Humble rmw_dds_common (Gid = char[24])

PRIMITIVES = {
    "bool": "boolean", "byte": "octet", "char": "octet", "uint8": "octet", "int8": "char",
    "int16": "short", "uint16": "unsigned short", "int32": "long", "uint32": "unsigned long",
    "int64": "long long", "uint64": "unsigned long long", "float32": "float", "float64": "double",
    "string": "string",
}
# IDL 4.2 keywords collide with identifiers case-insensitively (PointField's INT8); such names are written
# as IDL escaped identifiers (`_INT8`), which fastddsgen and idlc both map back to the plain name.
IDL_KEYWORDS = set("""abstract any alias attribute bitfield bitmask bitset boolean case char component connector
const consumes context custom default double exception emits enum eventtype factory false finder fixed float
getraises getter home import in inout interface local long manages map mirrorport module multiple native object
octet oneway out primarykey private port porttype provides public publishes raises readonly setraises setter
sequence short string struct supports switch true truncatable typedef typeid typename typeprefix unsigned union
uses valuebase valuetype void wchar wstring int8 uint8 int16 int32 int64 uint16 uint32 uint64""".split())


def ident(name):
    return "_" + name if name.lower() in IDL_KEYWORDS else name


FIELD_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
CONST_NAME = re.compile(r"^[A-Z][A-Z0-9_]*$")
CONST = re.compile(r"^(\S+)\s+([A-Za-z0-9_]+)\s*=(.*)$")
TYPE = re.compile(r"^(?P<base>[A-Za-z0-9_/]+?)(?:<=(?P<sbound>\d+))?(?:\[(?P<arr>(?:<=)?\d*)\])?$")


class MsgError(Exception):
    pass


def split_comment(line):
    code, _, comment = line.partition("#")
    return code.strip(), comment.strip()


def idl_type(pkg, base, sbound, where):
    """IDL spelling of a .msg base type and the include it needs (or None)."""
    if base in PRIMITIVES:
        t = PRIMITIVES[base]
        if base == "string" and sbound:
            t = f"string<{sbound}>"
        return t, None
    dep_pkg, _, name = base.rpartition("/")
    dep_pkg = dep_pkg or pkg
    if base == "Header":  # ROS 1 shorthand, accepted by rosidl
        dep_pkg, name = "std_msgs", "Header"
    if not re.match(r"^[A-Z][A-Za-z0-9]*$", name):
        raise MsgError(f"{where}: unknown type '{base}'")
    return f"{dep_pkg}::msg::dds_::{name}_", f"{dep_pkg}/msg/dds_/{name}_.idl"


EMPTY_MEMBER = "structure_needs_at_least_one_member"  # rosidl's member of a struct without fields


def parse(msg_path, pkg):
    """(header comment lines, constants [(idl type, NAME, value)], fields [(idl decl, name, comment)],
    includes) of one .msg."""
    return parse_lines(list(enumerate(msg_path.read_text().splitlines(), 1)), str(msg_path), pkg)


def split_srv(srv_path):
    """The request and response parts of a .srv: [(line number, text)] each, split at the `---` line."""
    lines = list(enumerate(srv_path.read_text().splitlines(), 1))
    cuts = [i for i, (_, text) in enumerate(lines) if text.strip() == "---"]
    if len(cuts) != 1:
        raise MsgError(f"{srv_path}: a .srv needs exactly one '---' line between request and response")
    return lines[: cuts[0]], lines[cuts[0] + 1:]


def parse_srv(srv_path, pkg):
    """(request, response) of one .srv, each as parse() returns it."""
    request, response = split_srv(srv_path)
    return parse_lines(request, str(srv_path), pkg), parse_lines(response, str(srv_path), pkg)


def parse_lines(lines, path, pkg):
    header, consts, fields, includes = [], [], [], []
    in_header = True  # the first comment block describes the message
    for no, raw in lines:
        where = f"{path}:{no}"
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            if in_header and stripped:
                header.append(stripped.lstrip("#").strip())
            in_header = in_header and (bool(stripped) or not header)
            continue
        in_header = False
        const = CONST.match(stripped)
        if const:  # 'type NAME=value' (a string value keeps any '#')
            ctype, cname, value = const[1], const[2], const[3].strip()
            if ctype != "string":
                value, _ = split_comment(value)
            if not CONST_NAME.match(cname) or ctype not in PRIMITIVES:
                raise MsgError(f"{where}: bad constant '{stripped}'")
            t, _ = idl_type(pkg, ctype, None, where)
            if ctype == "string":
                value = '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
            elif ctype == "bool":
                value = "TRUE" if value.lower() in ("true", "1") else "FALSE"
            consts.append((t, cname, value))
            continue
        code, comment = split_comment(stripped)
        parts = code.split()
        if len(parts) not in (2, 3):  # 3: field with a default value (not carried to DDS IDL)
            raise MsgError(f"{where}: expected 'type name [default]', got '{code}'")
        m = TYPE.match(parts[0])
        if not m or not FIELD_NAME.match(parts[1]) or "__" in parts[1] or parts[1].endswith("_"):
            raise MsgError(f"{where}: bad field '{code}' (ROS 2 field names are lower_snake_case)")
        t, inc = idl_type(pkg, m["base"], m["sbound"], where)
        if inc and inc not in includes:
            includes.append(inc)
        arr, fname = m["arr"], ident(parts[1])
        if arr is None:
            decl = f"{t} {fname};"
        elif arr == "":
            decl = f"sequence<{t}> {fname};"
        elif arr.startswith("<="):
            decl = f"sequence<{t}, {arr[2:]}> {fname};"
        else:
            decl = f"{t} {fname}[{arr}];"
        fields.append((decl, parts[1], comment))
    if not fields:  # IDL structs cannot be empty: rosidl's placeholder member
        fields.append((f"octet {EMPTY_MEMBER};", EMPTY_MEMBER, ""))

    return header, consts, fields, includes


def struct_lines(name, parsed):
    header, consts, fields, _ = parsed
    out = []
    if consts:
        out.append(f"      module {name}_Constants {{")
        out += [f"        const {t} {ident(c)} = {v};" for t, c, v in consts]
        out.append("      };")
    out += [f"      // {h}" for h in header if h]
    out.append(f"      struct {name}_ {{")
    for decl, _, comment in fields:
        out.append(f"        {decl}" + (f"  // {comment}" if comment else ""))
    out.append("      };")
    return out


def idl_file(pkg, kind, name, parts):
    """One IDL file of module pkg::<kind>::dds_ with the structs [(struct name, parsed)]."""
    includes = []
    for _, parsed in parts:
        includes += [inc for inc in parsed[3] if inc not in includes]
    guard = f"__{pkg}__{kind}__{name}___idl__"
    out = [f"// Generated from {pkg}/{kind}/{name}.{kind} by idl/msg2idl.py: edit the .{kind}, then rerun it.",
           f"#ifndef {guard}", f"#define {guard}", ""]
    out += [f'#include "{inc}"' for inc in includes]
    if includes:
        out.append("")
    out += [f"module {pkg} {{", f"  module {kind} {{", "    module dds_ {"]
    for struct_name, parsed in parts:
        out += struct_lines(struct_name, parsed)
    out += ["    };", "  };", "};", "", f"#endif  // {guard}", ""]
    return "\n".join(out)


def convert(msg_path, pkg):
    return idl_file(pkg, "msg", msg_path.stem, [(msg_path.stem, parse(msg_path, pkg))])


def convert_srv(srv_path, pkg):
    request, response = parse_srv(srv_path, pkg)
    name = srv_path.stem
    return idl_file(pkg, "srv", name, [(f"{name}_Request", request), (f"{name}_Response", response)])


def messages(gid_layout="jazzy"):
    """[(pkg, name, .msg path)] of every message compiled in; Gid layout 'jazzy' or 'humble'."""
    out = []
    for root in IDL_ROOTS:
        for msg in sorted(root.glob("*/msg/*.msg")):
            pkg = msg.parent.parent.name
            humble = root != ROOT
            if pkg == "rmw_dds_common" and humble != (gid_layout == "humble"):
                continue
            out.append((pkg, msg.stem, msg))
    return out


def services():
    """[(pkg, name, .srv path)] of every service compiled in."""
    return [(srv.parent.parent.name, srv.stem, srv) for srv in sorted(ROOT.glob("*/srv/*.srv"))]


def main(argv):
    check = "--check" in argv
    stale, count = [], 0
    sources = [(msg, convert) for root in IDL_ROOTS for msg in sorted(root.glob("*/msg/*.msg"))]
    sources += [(srv, convert_srv) for _, _, srv in services()]
    for src, conv in sources:
        pkg = src.parent.parent.name
        target = src.parent / "dds_" / f"{src.stem}_.idl"
        try:
            text = conv(src, pkg)
        except MsgError as e:
            print(f"msg2idl: {e}", file=sys.stderr)
            return 2
        count += 1
        if target.exists() and target.read_text() == text:
            continue
        stale.append(target)
        if not check:
            target.parent.mkdir(exist_ok=True)
            target.write_text(text)
    # An ament package (CMakeLists.txt.ros2) must list every one of its .msg files.
    for ament in sorted(ROOT.glob("*/CMakeLists.txt.ros2")):
        listed = ament.read_text()
        for msg in sorted(ament.parent.glob("msg/*.msg")):
            if f'"msg/{msg.name}"' not in listed:
                print(f"msg2idl: {ament} does not list msg/{msg.name}", file=sys.stderr)
                return 1
    if check and stale:
        print("msg2idl: IDL out of date with its .msg (run idl/msg2idl.py):", file=sys.stderr)
        for s in stale:
            print(f"  {s}", file=sys.stderr)
        return 1
    print(f"msg2idl: {count} messages and services, {len(stale)} {'stale' if check else 'written'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
