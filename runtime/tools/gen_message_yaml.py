#!/usr/bin/python3
"""Writes the message printers of `corn topic echo` from our IDL files.

fastddsgen's C++ has no reflection, so a generic echo needs code per type. This script reads the
IDL subset that idl/<pkg>/msg/*.idl use (modules, structs, const modules, primitive fields, strings,
sequences, fixed arrays, nested struct types; comments, #include and #ifndef guards are skipped)
and writes:

  <out>.hpp  to_yaml(const pkg::msg::T&, int indent, const YamlStyle&) declared for every struct;
  <out>.cpp  their definitions, and message_ops(): ROS type name -> subscribe + print functions,
             for every type the runtime has a type_info<T>() for (file idl/<pkg>/msg/<T>.idl).

Anything outside that subset (typedef, union, enum, bitsets, maps ...) stops the build with the
file and line, so a new IDL construct is noticed rather than printed wrongly.

Usage: gen_message_yaml.py OUT_BASENAME IDL_FILE...
"""

import os
import re
import sys

PRIMITIVES = {
    "boolean": "bool",
    "octet": "uint",
    "char": "int",
    "wchar": "int",
    "int8": "int",
    "uint8": "uint",
    "int16": "int",
    "uint16": "uint",
    "int32": "int",
    "uint32": "uint",
    "int64": "int",
    "uint64": "uint",
    "short": "int",
    "long": "int",
    "float": "float",
    "double": "double",
}
# Multi-word IDL primitives, longest first.
MULTIWORD = [
    (["unsigned", "long", "long"], "uint"),
    (["long", "long"], "int"),
    (["unsigned", "long"], "uint"),
    (["unsigned", "short"], "uint"),
    (["long", "double"], "double"),
]


class IdlError(Exception):
    pass


TOKEN_RE = re.compile(r"\s+|//[^\n]*|/\*.*?\*/|::|[A-Za-z_][A-Za-z0-9_]*|[0-9][0-9A-Za-z_.+-]*|\"(?:\\.|[^\"\\])*\"|'(?:\\.|[^'\\])*'|.",
                      re.S)


def tokenize(path, text):
    """(token, line) pairs; comments and preprocessor lines dropped."""
    lines = []
    for line in text.split("\n"):
        lines.append("" if line.lstrip().startswith("#") else line)
    text = "\n".join(lines)
    tokens = []
    line = 1
    for m in TOKEN_RE.finditer(text):
        tok = m.group(0)
        if not tok.isspace() and not tok.startswith("//") and not tok.startswith("/*"):
            tokens.append((tok, line))
        line += tok.count("\n")
    return tokens


class Parser:
    def __init__(self, path, tokens):
        self.path = path
        self.tokens = tokens
        self.pos = 0
        self.structs = []  # (scope list, name, fields)
        self.consts = []  # (scope list, IDL type words, name, value text): for the .msg text

    def error(self, message):
        line = self.tokens[min(self.pos, len(self.tokens) - 1)][1] if self.tokens else 0
        raise IdlError("%s:%d: %s" % (self.path, line, message))

    def peek(self, k=0):
        i = self.pos + k
        return self.tokens[i][0] if i < len(self.tokens) else None

    def take(self, expected=None):
        tok = self.peek()
        if tok is None:
            self.error("unexpected end of file" + (" (expected '%s')" % expected if expected else ""))
        if expected is not None and tok != expected:
            self.error("expected '%s', found '%s'" % (expected, tok))
        self.pos += 1
        return tok

    def ident(self):
        tok = self.take()
        if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", tok):
            self.error("expected a name, found '%s'" % tok)
        return tok

    def parse(self):
        self.definitions([], top=True)
        return self.structs

    def skip_annotations(self):
        while self.peek() == "@":
            self.take("@")
            self.ident()
            if self.peek() == "(":
                depth = 0
                while True:
                    tok = self.take()
                    depth += tok == "("
                    depth -= tok == ")"
                    if depth == 0:
                        break

    def definitions(self, scope, top=False):
        while True:
            self.skip_annotations()
            tok = self.peek()
            if tok is None:
                if not top:
                    self.error("unexpected end of file inside module %s" % "::".join(scope))
                return
            if tok == "}":
                if top:
                    self.error("unbalanced '}'")
                return
            if tok == "module":
                self.take()
                name = self.ident()
                self.take("{")
                self.definitions(scope + [name])
                self.take("}")
                self.take(";")
            elif tok == "struct":
                self.struct(scope)
            elif tok == "const":
                self.take("const")
                words = []
                while self.peek(1) != "=":
                    words.append(self.take())
                name = self.ident()
                self.take("=")
                value = []
                while self.peek() != ";":
                    value.append(self.take())
                self.take(";")
                self.consts.append((scope, words, name, "".join(value)))
            else:
                self.error("'%s' is not supported by gen_message_yaml.py (modules, structs and consts only)" % tok)

    def struct(self, scope):
        self.take("struct")
        name = self.ident()
        if self.peek() == ";":  # forward declaration
            self.take()
            return
        if self.peek() == ":":
            self.error("struct inheritance is not supported")
        self.take("{")
        fields = []
        while self.peek() != "}":
            self.skip_annotations()
            ftype = self.type_spec()
            while True:
                fname = self.ident()
                dims = []
                while self.peek() == "[":
                    self.take("[")
                    dims.append(self.integer())
                    self.take("]")
                t = ftype
                for n in reversed(dims):
                    t = ("array", t, n)
                fields.append((fname, t))
                if self.peek() == ",":
                    self.take(",")
                    continue
                break
            self.take(";")
        self.take("}")
        self.take(";")
        if not fields:
            self.error("struct %s has no members" % name)
        self.structs.append((scope, name, fields))

    def integer(self):
        tok = self.take()
        try:
            return int(tok, 0)
        except ValueError:
            self.error("expected an integer, found '%s' (named bounds are not supported)" % tok)

    def scoped_name(self):
        parts = []
        if self.peek() == "::":
            self.take()
        parts.append(self.ident())
        while self.peek() == "::":
            self.take()
            parts.append(self.ident())
        return parts

    def type_spec(self):
        for words, kind in MULTIWORD:
            if all(self.peek(i) == w for i, w in enumerate(words)):
                self.pos += len(words)
                return ("prim", kind, " ".join(words))
        tok = self.peek()
        if tok in ("string", "wstring"):
            self.take()
            bound = None
            if self.peek() == "<":
                self.take("<")
                bound = self.integer()
                self.take(">")
            return ("string", tok, bound)
        if tok == "sequence":
            self.take()
            self.take("<")
            inner = self.type_spec()
            bound = None
            if self.peek() == ",":
                self.take(",")
                bound = self.integer()
            self.take(">")
            return ("seq", inner, bound)
        if tok in PRIMITIVES:
            self.take()
            return ("prim", PRIMITIVES[tok], tok)
        if tok in ("map", "union", "enum", "bitset", "bitmask", "any", "fixed", "typedef"):
            self.error("'%s' is not supported by gen_message_yaml.py" % tok)
        return ("named", self.scoped_name(), self.path, self.tokens[self.pos - 1][1])


def resolve(structs):
    """Replaces ("named", parts, ...) by ("struct", "a::b::C") using IDL scoping (innermost first)."""
    known = {"::".join(scope + [name]) for scope, name, _ in structs}

    def fix(t, scope):
        if t[0] == "named":
            parts, path, line = t[1], t[2], t[3]
            for k in range(len(scope), -1, -1):
                candidate = "::".join(scope[:k] + parts)
                if candidate in known:
                    return ("struct", candidate)
            raise IdlError("%s:%d: unknown type '%s'" % (path, line, "::".join(parts)))
        if t[0] in ("seq",):
            return ("seq", fix(t[1], scope)) + tuple(t[2:])
        if t[0] == "array":
            return ("array", fix(t[1], scope), t[2])
        return t

    return [(scope, name, [(f, fix(t, scope)) for f, t in fields]) for scope, name, fields in structs]


def is_scalar(t):
    return t[0] in ("prim", "string")


def scalar_expr(t, expr):
    if t[0] == "string":
        return "yaml_string(%s)" % expr
    kind = t[1]
    if kind == "bool":
        return "yaml_bool(%s)" % expr
    if kind == "int":
        return "yaml_int(static_cast<int64_t>(%s))" % expr
    if kind == "uint":
        return "yaml_uint(static_cast<uint64_t>(%s))" % expr
    if kind == "float":
        return "yaml_float(%s)" % expr
    return "yaml_double(%s)" % expr


def element_lambda(t):
    """A C++ lambda printing one element of type t as a block at `indent`: (const auto&, int) -> string."""
    if t[0] == "struct":
        return "[&style](const auto& e, int in) { return to_yaml(e, in, style); }"
    raise IdlError("internal: element_lambda of %r" % (t,))


def field_code(name, t, expr):
    if is_scalar(t):
        return '  out += pad + "%s: " + %s + "\\n";\n' % (name, scalar_expr(t, expr))
    if t[0] == "struct":
        return '  out += pad + "%s:\\n" + to_yaml(%s, indent + 2, style);\n' % (name, expr)
    if t[0] in ("seq", "array"):
        inner = t[1]
        if is_scalar(inner):
            return ('  out += pad + "%s: " + yaml_flow_list(%s, style, [](const auto& e) { return %s; }) + "\\n";\n'
                    % (name, expr, scalar_expr(inner, "e")))
        if inner[0] == "struct":
            return ('  out += pad + "%s:";\n  yaml_block_list(out, %s, indent, style, %s);\n'
                    % (name, expr, element_lambda(inner)))
        raise IdlError("field '%s': sequences of sequences or arrays are not supported" % name)
    raise IdlError("internal: field %s of %r" % (name, t))


def main(argv):
    if len(argv) < 3:
        sys.stderr.write("usage: gen_message_yaml.py OUT_BASENAME IDL_FILE...\n")
        return 2
    out_base = argv[1]
    structs = []
    registered = []  # (cpp name, ros name) of the types the runtime knows (file stem = struct name)
    includes = []
    seen = set()
    try:
        for path in sorted(argv[2:]):
            with open(path, encoding="utf-8") as f:
                text = f.read()
            stem = os.path.splitext(os.path.basename(path))[0]
            pkg = os.path.basename(os.path.dirname(os.path.dirname(os.path.abspath(path))))
            includes.append("%s/msg/%s.h" % (pkg, stem))
            for scope, name, fields in Parser(path, tokenize(path, text)).parse():
                full = "::".join(scope + [name])
                if full in seen:
                    continue
                seen.add(full)
                structs.append((scope, name, fields))
                if scope == [pkg, "msg"] and name == stem:
                    registered.append((full, "%s/msg/%s" % (pkg, name)))
        structs = resolve(structs)
        bodies = []
        for scope, name, fields in structs:
            full = "::".join(scope + [name])
            code = "std::string to_yaml(const %s& m, int indent, const YamlStyle& style) {\n" % full
            code += "  const std::string pad(static_cast<std::size_t>(indent), ' ');\n"
            code += "  std::string out;\n"
            uses_style = False
            for fname, t in fields:
                try:
                    line = field_code(fname, t, "m.%s()" % fname)
                except IdlError as e:
                    raise IdlError("struct %s: %s" % (full, e))
                uses_style = uses_style or "style" in line
                code += line
            if not uses_style:
                code += "  static_cast<void>(style);\n"
            code += "  return out;\n}\n"
            bodies.append(code)
    except (IdlError, OSError) as e:
        sys.stderr.write("gen_message_yaml.py: %s\n" % e)
        return 1

    hpp = ["// Generated by runtime/tools/gen_message_yaml.py from idl/: do not edit.",
           "#pragma once", "", "#include <string>", "", '#include "message_yaml.hpp"', ""]
    for scope, name, _ in structs:
        hpp.append("namespace %s { class %s; }" % ("::".join(scope), name))
    hpp += ["", "namespace cornfusion::tools {", ""]
    for scope, name, _ in structs:
        hpp.append("/// The fields of `m` as YAML lines indented by `indent` spaces.")
        hpp.append("std::string to_yaml(const %s& m, int indent, const YamlStyle& style = {});"
                   % "::".join(scope + [name]))
    hpp += ["", "}  // namespace cornfusion::tools", ""]

    cpp = ["// Generated by runtime/tools/gen_message_yaml.py from idl/: do not edit.",
           '#include "%s"' % (os.path.basename(out_base) + ".hpp"), "", "#include <cstdint>", "#include <map>",
           "#include <memory>", "#include <string>", ""]
    cpp += ['#include "%s"' % i for i in includes]
    cpp += ['#include "probe.hpp"', "", "namespace cornfusion::tools {", ""]
    cpp += bodies
    cpp += ["const std::map<std::string, MessageOps>& message_ops() {",
            "  static const std::map<std::string, MessageOps> ops = {"]
    for full, ros in registered:
        cpp.append('      {"%s", MessageOps{' % ros)
        cpp.append("          [](Probe& probe, const std::string& topic, const runtime::Qos& qos, MessageCallback cb) {")
        cpp.append("            probe.subscribe_erased<%s>(topic, qos, std::move(cb));" % full)
        cpp.append("          },")
        cpp.append("          [](const void* m, const YamlStyle& style) {")
        cpp.append("            return to_yaml(*static_cast<const %s*>(m), 0, style);" % full)
        cpp.append("          }}},")
    cpp += ["  };", "  return ops;", "}", "", "}  // namespace cornfusion::tools", ""]

    for path, lines in ((out_base + ".hpp", hpp), (out_base + ".cpp", cpp)):
        with open(path, "w", encoding="utf-8") as f:
            f.write("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
