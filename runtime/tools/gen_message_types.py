#!/usr/bin/python3
"""Writes the generic message table of the runtime from our IDL files (idl/, the only source of types).

fastddsgen's C++ has no reflection, so a recorder, a player or a bridge that handle any topic need code
per type. This script reads idl/<pkg>/msg/*.idl with the parser of gen_message_yaml.py and writes
<out>.cpp with cornfusion::runtime::message_types(): ROS type name -> MessageType (message_types.hpp):

  info        type_info<T>() (names, Fast DDS type support: typed subscribe / publish through the
              erased Component API);
  definition  the ROS 2 .msg text of the type and of every type it uses, concatenated as rosbag2 and
              MCAP's `ros2msg` schema encoding expect: the type's own text, then for each dependency
              (depth first, each once) a line of 80 '=', a line `MSG: pkg/msg/Type` and its text.
              Constants (module T_Constants of the IDL) come first as `type NAME=value`;
  serialize   T -> CDR bytes with the 4-byte encapsulation header (what DDS and a ROS 2 bag carry);
  deserialize the reverse, into a new T (throws std::runtime_error on bytes that do not decode).

The .msg text uses fully qualified names (`std_msgs/msg/Header header`), the same form as the MSG:
lines, so a reader resolves every type by exact name.

Usage: gen_message_types.py OUT_BASENAME IDL_FILE...
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gen_message_yaml as idl  # noqa: E402  (the one IDL parser)

# IDL primitive (as written) -> ROS 2 .msg primitive.
MSG_PRIMITIVES = {
    "boolean": "bool",
    "octet": "byte",
    "char": "char",
    "wchar": "wchar",
    "int8": "int8",
    "uint8": "uint8",
    "int16": "int16",
    "uint16": "uint16",
    "int32": "int32",
    "uint32": "uint32",
    "int64": "int64",
    "uint64": "uint64",
    "short": "int16",
    "unsigned short": "uint16",
    "long": "int32",
    "unsigned long": "uint32",
    "long long": "int64",
    "unsigned long long": "uint64",
    "float": "float32",
    "double": "float64",
}


def ros_name(cpp):
    """"sensor_msgs::msg::PointField" -> "sensor_msgs/msg/PointField"."""
    return cpp.replace("::", "/")


def msg_type(t):
    """The .msg spelling of IDL type t (arrays and sequences without their brackets) and its brackets."""
    if t[0] == "prim":
        if t[2] not in MSG_PRIMITIVES:
            raise idl.IdlError("IDL type '%s' has no ROS 2 .msg equivalent" % t[2])
        return MSG_PRIMITIVES[t[2]], ""
    if t[0] == "string":
        return t[1] + ("" if t[2] is None else "<=%d" % t[2]), ""
    if t[0] == "struct":
        return ros_name(t[1]), ""
    if t[0] == "seq":
        inner, brackets = msg_type(t[1])
        if brackets:
            raise idl.IdlError("sequences of arrays or sequences have no .msg form")
        return inner, "[]" if t[2] is None else "[<=%d]" % t[2]
    if t[0] == "array":
        inner, brackets = msg_type(t[1])
        if brackets:
            raise idl.IdlError("multi-dimensional arrays have no .msg form")
        return inner, "[%d]" % t[2]
    raise idl.IdlError("internal: msg_type of %r" % (t,))


def const_type(words):
    key = " ".join(words)
    if key in MSG_PRIMITIVES:
        return MSG_PRIMITIVES[key]
    if words and words[0] in ("string", "wstring"):
        return words[0]
    raise idl.IdlError("constant of type '%s' has no ROS 2 .msg equivalent" % key)


def own_text(full, fields, consts):
    lines = []
    for words, name, value in consts.get(full, []):
        lines.append("%s %s=%s" % (const_type(words), name, value))
    for fname, t in fields:
        base, brackets = msg_type(t)
        lines.append("%s%s %s" % (base, brackets, fname))
    return "\n".join(lines) + "\n"


def used_structs(t):
    if t[0] == "struct":
        return [t[1]]
    if t[0] in ("seq", "array"):
        return used_structs(t[1])
    return []


def definition(full, by_name, texts):
    order = []
    seen = {full}

    def visit(name):
        for _, t in by_name[name]:
            for dep in used_structs(t):
                if dep not in seen:
                    seen.add(dep)
                    order.append(dep)
                    visit(dep)

    visit(full)
    out = texts[full]
    for dep in order:
        out += "=" * 80 + "\n" + "MSG: " + ros_name(dep) + "\n" + texts[dep]
    return out


def cpp_string(text):
    """A C++ string literal (concatenated pieces, one per line of text)."""
    pieces = []
    for line in text.split("\n")[:-1]:
        pieces.append('"%s\\n"' % line.replace("\\", "\\\\").replace('"', '\\"'))
    return "\n      ".join(pieces) if pieces else '""'


def main(argv):
    if len(argv) < 3:
        sys.stderr.write("usage: gen_message_types.py OUT_BASENAME IDL_FILE...\n")
        return 2
    out_base = argv[1]
    structs = []
    consts = {}  # struct full name -> [(type words, name, value)]
    registered = []
    includes = []
    seen = set()
    try:
        for path in sorted(argv[2:]):
            with open(path, encoding="utf-8") as f:
                text = f.read()
            stem = os.path.splitext(os.path.basename(path))[0]
            pkg = os.path.basename(os.path.dirname(os.path.dirname(os.path.abspath(path))))
            includes.append("%s/msg/%s.h" % (pkg, stem))
            parser = idl.Parser(path, idl.tokenize(path, text))
            for scope, name, fields in parser.parse():
                full = "::".join(scope + [name])
                if full in seen:
                    continue
                seen.add(full)
                structs.append((scope, name, fields))
                if scope == [pkg, "msg"] and name == stem:
                    registered.append(full)
            for scope, words, name, value in parser.consts:
                # module T_Constants { ... } next to struct T (ROS 2's IDL form of .msg constants)
                if scope and scope[-1].endswith("_Constants"):
                    owner = "::".join(scope[:-1] + [scope[-1][: -len("_Constants")]])
                    entry = (words, name, value)
                    if entry not in consts.setdefault(owner, []):
                        consts[owner].append(entry)
        structs = idl.resolve(structs)
        by_name = {"::".join(s + [n]): f for s, n, f in structs}
        texts = {}
        for full, fields in by_name.items():
            try:
                texts[full] = own_text(full, fields, consts)
            except idl.IdlError as e:
                raise idl.IdlError("struct %s: %s" % (full, e))
    except (idl.IdlError, OSError) as e:
        sys.stderr.write("gen_message_types.py: %s\n" % e)
        return 1

    cpp = ["// Generated by runtime/tools/gen_message_types.py from idl/: do not edit.",
           '#include "cornfusion/runtime/message_types.hpp"', "",
           "#include <cstdint>", "#include <map>", "#include <memory>", "#include <stdexcept>", "#include <string>",
           "#include <vector>", "", "#include <fastcdr/Cdr.h>", "#include <fastcdr/FastBuffer.h>",
           "#include <fastcdr/exceptions/Exception.h>", ""]
    cpp += ['#include "%s"' % i for i in includes]
    cpp += ["", "namespace cornfusion::runtime {", "namespace {", "",
            "template <typename T>",
            "void serialize_cdr(const void* message, std::vector<uint8_t>& out) {",
            "  const T& m = *static_cast<const T*>(message);",
            "  out.assign(T::getCdrSerializedSize(m) + 4, 0);  // padding is skipped, not written: zero it",
            "  eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(out.data()), out.size());",
            "  eprosima::fastcdr::Cdr ser(buffer, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);",
            "  ser.serialize_encapsulation();",
            "  m.serialize(ser);",
            "  out.resize(ser.getSerializedDataLength());",
            "}", "",
            "template <typename T>",
            "std::shared_ptr<const void> deserialize_cdr(const uint8_t* data, std::size_t size) {",
            "  if (size < 4) throw std::runtime_error(\"CDR data of \" + std::to_string(size) + \" bytes: no encapsulation header\");",
            "  if (data[0] != 0 || data[1] > 1) throw std::runtime_error(\"unsupported CDR encapsulation (not CDR_BE / CDR_LE)\");",
            "  auto m = std::make_shared<T>();",
            "  try {",
            "    eprosima::fastcdr::FastBuffer buffer(const_cast<char*>(reinterpret_cast<const char*>(data)), size);",
            "    eprosima::fastcdr::Cdr deser(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);",
            "    deser.read_encapsulation();",
            "    m->deserialize(deser);",
            "  } catch (const eprosima::fastcdr::exception::Exception& e) {",
            "    throw std::runtime_error(std::string(\"CDR data does not decode: \") + e.what());",
            "  } catch (const std::bad_alloc&) {",
            "    throw std::runtime_error(\"CDR data does not decode: a length beyond memory\");",
            "  } catch (const std::length_error&) {",
            "    throw std::runtime_error(\"CDR data does not decode: a length beyond limits\");",
            "  }",
            "  return m;",
            "}", "",
            "}  // namespace", "",
            "const std::map<std::string, MessageType>& message_types() {",
            "  static const std::map<std::string, MessageType> types = {"]
    for full in registered:
        cpp.append('      {"%s", MessageType{&type_info<%s>(),' % (ros_name(full), full))
        cpp.append("      %s," % cpp_string(definition(full, by_name, texts)))
        cpp.append("      &serialize_cdr<%s>, &deserialize_cdr<%s>}}," % (full, full))
    cpp += ["  };", "  return types;", "}", "", "}  // namespace cornfusion::runtime", ""]
    with open(out_base + ".cpp", "w", encoding="utf-8") as f:
        f.write("\n".join(cpp))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
