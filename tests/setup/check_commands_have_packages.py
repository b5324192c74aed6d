#!/usr/bin/env python3
"""tests/setup/check_commands_have_packages.py SOURCE_DIR [--without PACKAGE]: every external
command and Python module that the tests, scripts and CI call comes from a Debian 12 package that
scripts/setup installs (or from one every Debian system has). A fresh machine that ran only
`scripts/hip test` must not meet `command not found` in the middle of the suite.

Scanned: the shell scripts (by extension or shebang) and CMake files under tests/, scripts/,
.ci/ and cmake/, and the Python files there and under host_tools/ (hipctl and hip-sim run
host_tools/plot/plot_csv.py in the tests). A small shell lexer finds the words in command
position (after ; & | && || ( $( ` newlines and keywords, through prefixes such as exec, timeout
and chrt, inside `bash -c` strings, trap handlers, arrays later run as "${NAME[@]}"); Python
imports come from the syntax tree, Python's own commands from shutil.which("X") and from literal
argv lists handed to subprocess; CMake's from find_program and literal COMMAND words.

Each command found must be in COMMANDS below with its package, and that package must be in
scripts/setup's PACKAGES, be pulled in by one that is (the `via` column), or be Essential /
Priority required in Debian 12 (present on every Debian system, a minimal debootstrap included).
A command the table does not know fails too: whoever adds a call adds its package. On this
machine the table is also held against dpkg: a command's file must belong to the package the
table names, and every command and module found must be installed (the test runs after
scripts/setup).

--without PACKAGE: check as if scripts/setup lacked PACKAGE and succeed only when that makes the
check fail naming it (the check's own proof that it can fail). Exit 0 pass, 1 fail, 2 bad input.
"""
import ast
import importlib.util
import os
import re
import subprocess
import sys

# Debian 12 packages with "Essential: yes": on every Debian system, never listed in scripts/setup.
# util-linux (unshare, chrt, taskset) is one of them.
ESSENTIAL = {"bash", "coreutils", "diffutils", "dpkg", "findutils", "grep", "gzip", "libc-bin",
             "sed", "tar", "util-linux", "ncurses-bin", "debianutils", "hostname"}
# "Priority: required" (not Essential, but in every debootstrap variant, minbase included).
REQUIRED = {"mawk", "apt"}

# command -> (Debian package, listed package that pulls it in or None). BUSYBOX: a busybox applet
# of the VM guest (scripts that start with #!/bin/busybox sh run there).
COMMANDS = {
    "ip": ("iproute2", None),            # tests/hal/run_in_netns.sh: loopback and the multicast route
    "unshare": ("util-linux", None),     # network namespaces for the multicast tests
    "chrt": ("util-linux", None),        # SCHED_FIFO for the real-time processes when root
    "taskset": ("util-linux", None),     # CPU pinning in the vcan VM guest
    "tmux": ("tmux", None),              # drives the interactive jog UI in its test
    "clang-format": ("clang-format", None),         # the formatting check (tests/format)
    "clang-format-14": ("clang-format-14", "clang-format"),  # the version it pins
    "stress-ng": ("stress-ng", None),    # CPU load beside the fault-rate benchmark
    "setpriv": ("util-linux", None),     # the benchmark's runs without SCHED_FIFO (CAP_SYS_NICE dropped)
    "pgrep": ("procps", None),           # the jog UI's pid in its test
    "log2asc": ("can-utils", None),      # reads hipctl's candump logs
    "candump": ("can-utils", None),
    "qemu-system-x86_64": ("qemu-system-x86", None),  # the SocketCAN VM
    "qemu-system-arm": ("qemu-system-arm", None),     # the STM32F405 image
    "arm-none-eabi-g++": ("gcc-arm-none-eabi", None),
    "arm-none-eabi-size": ("binutils-arm-none-eabi", "gcc-arm-none-eabi"),
    "arm-none-eabi-objcopy": ("binutils-arm-none-eabi", "gcc-arm-none-eabi"),
    "arm-none-eabi-nm": ("binutils-arm-none-eabi", "gcc-arm-none-eabi"),       # the image's symbols
    "arm-none-eabi-objdump": ("binutils-arm-none-eabi", "gcc-arm-none-eabi"),  # the soft-double call graph
    "arm-none-eabi-readelf": ("binutils-arm-none-eabi", "gcc-arm-none-eabi"),  # its load segments
    "c++filt": ("binutils", "g++"),      # tests/mcu/profile_cycle.py: readable symbol names
    "st-flash": ("stlink-tools", None),  # scripts/hip flash: ST-LINK probes
    "openocd": ("openocd", None),        # scripts/hip flash: any SWD probe
    "dfu-util": ("dfu-util", None),      # scripts/hip flash: USB DFU (the ODrive's bootloader)
    "busybox": ("busybox-static", None),  # the VM's initramfs: a static busybox
    "clang++": ("clang", None),          # libFuzzer targets (libclang-rt-14-dev: the fuzzer runtime)
    "clang++-14": ("clang-14", "clang"),
    "xz": ("xz-utils", None),            # kernel modules of the VM, whichever way they are packed
    "zstd": ("zstd", None),
    "python3": ("python3-minimal", "python3"),
    "cmake": ("cmake", None),
    "ctest": ("cmake", None),
    "git": ("git", None),
    "apt-get": ("apt", None),
    "apt-cache": ("apt", None),
    "dpkg-query": ("dpkg", None),
    "dpkg-deb": ("dpkg", None),
    "ldd": ("libc-bin", None),
    "awk": ("mawk", None),
    "bash": ("bash", None),
    "sh": ("dash", "bash"),
    "sed": ("sed", None),
    "grep": ("grep", None),
    "gzip": ("gzip", None),
    "find": ("findutils", None),
    "xargs": ("findutils", None),
    "diff": ("diffutils", None),
    "cmp": ("diffutils", None),
    "tput": ("ncurses-bin", None),
}
COREUTILS = ("basename cat chmod cp cut date dirname env head id ln ls mkdir mkfifo mktemp mv nproc "
             "printf readlink rm rmdir seq sleep sort stat stty tail tee timeout touch tr truncate true "
             "false uname wc yes").split()
for _c in COREUTILS:
    COMMANDS[_c] = ("coreutils", None)
BUSYBOX = ("busybox-static", None)

# Python modules outside the standard library -> (package, via). python-can's udp_multicast
# interface imports msgpack, and matplotlib numpy: listed so that their packages stay listed.
MODULES = {
    "can": ("python3-can", None),
    "msgpack": ("python3-msgpack", None),
    "numpy": ("python3-numpy", None),
    "matplotlib": ("python3-matplotlib", None),
    # Not packaged in Debian 12: tests/epos/check_eds.py reads the EDS with its own parser and
    # loads it with canopen only where that is installed by hand.
    "canopen": (None, None),
}
IMPLIED_MODULES = {"can": ["msgpack"], "matplotlib": ["numpy"]}

SHELL_BUILTINS = set("""
. : [ [[ ]] alias bg break builtin cd command continue declare echo eval exec exit export false
fg getopts hash jobs kill let local mapfile printf pwd read readarray readonly return set shift
shopt source test trap true type typeset ulimit umask unalias unset wait
""".split())
KEYWORDS = set("if then else elif fi do done while until for in case esac function select time ! { }".split())
# Commands that run another command: the words after their options are a command again.
PREFIXES = {"exec", "command", "timeout", "chrt", "taskset", "nice", "nohup", "env", "unshare", "time"}


class Word:
    def __init__(self, line):
        self.line = line
        self.text = ""          # the word with quotes removed (expansions kept verbatim)
        self.literal = True     # no expansion anywhere: a name we can check
        self.quoted = ""        # concatenated contents of quoted parts (for bash -c, trap)
        self.subs = []          # token lists of $( ) and ` ` inside the word
        self.array = None       # NAME=( ... ): the element words


class Lexer:
    """Just enough of the POSIX shell grammar to find command words: words, operators,
    quotes, expansions, command substitutions, comments and here-documents."""

    OPS = ["&&", "||", ";;", "<<-", "<<", ">>", ">&", "<&", "&>", "|&", ";", "&", "|", "(", ")", "<", ">", "\n"]

    def __init__(self, text, line=1):
        self.s, self.i, self.line = text, 0, line
        self.heredocs = []      # (line, body) of every here-document
        self.pending = []       # delimiters whose bodies start after the current line

    def peek(self, k=0):
        j = self.i + k
        return self.s[j] if j < len(self.s) else ""

    def tokens(self, stop=None):
        out = []
        while self.i < len(self.s):
            c = self.peek()
            if stop and c == stop:
                self.i += 1
                return out
            if c in " \t":
                self.i += 1
            elif c == "\\" and self.peek(1) == "\n":
                self.i += 2
                self.line += 1
            elif c == "#":
                while self.i < len(self.s) and self.peek() != "\n":
                    self.i += 1
            elif c == "\n":
                self.i += 1
                out.append(("op", "\n", self.line))
                self.line += 1
                self.read_heredoc_bodies()
            else:
                op = next((o for o in self.OPS if self.s.startswith(o, self.i)), None)
                if self.s.startswith("<(", self.i) or self.s.startswith(">(", self.i):
                    op = None  # process substitution: a word
                if op and op != "\n":
                    self.i += len(op)
                    out.append(("op", op, self.line))
                    if op in ("<<", "<<-"):
                        while self.peek() in " \t":
                            self.i += 1
                        w = self.word()
                        self.pending.append((w.text, op == "<<-"))
                else:
                    out.append(("word", self.word(), self.line))
        return out

    def read_heredoc_bodies(self):
        for delim, strip in self.pending:
            start, body = self.line, []
            while self.i < len(self.s):
                end = self.s.find("\n", self.i)
                end = len(self.s) if end < 0 else end
                row = self.s[self.i:end]
                self.i = end + 1
                self.line += 1
                if (row.lstrip("\t") if strip else row) == delim:
                    break
                body.append(row)
            self.heredocs.append((start, "\n".join(body)))
        self.pending = []

    def skip_balanced(self, open_c, close_c):
        depth = 1
        while self.i < len(self.s) and depth:
            c = self.peek()
            if c == "\n":
                self.line += 1
            if c == "\\":
                self.i += 1
            elif c == open_c:
                depth += 1
            elif c == close_c:
                depth -= 1
            self.i += 1

    def substitution(self, w, close):
        sub = Lexer(self.s, self.line)
        sub.i = self.i
        w.subs.append(sub.tokens(stop=close))
        self.heredocs += sub.heredocs
        self.i, self.line = sub.i, sub.line
        w.literal = False

    def dollar(self, w):
        self.i += 1
        c = self.peek()
        if c == "(" and self.peek(1) == "(":
            self.i += 2
            self.skip_balanced("(", ")")
            self.i += 1
        elif c == "(":
            self.i += 1
            self.substitution(w, ")")
        elif c == "{":
            self.i += 1
            self.skip_balanced("{", "}")
        else:
            while self.peek() and (self.peek().isalnum() or self.peek() in "_@*#?$!-0"):
                self.i += 1
                if not self.peek(-1).isalnum() and self.peek(-1) != "_":
                    break
        w.text += "$"
        w.literal = False

    def word(self):
        w = Word(self.line)
        while self.i < len(self.s):
            c = self.peek()
            if c in "<>" and self.peek(1) == "(" and not w.text:
                self.i += 2
                self.substitution(w, ")")
                continue
            if c in " \t\n;&|()<>":
                if c == "(" and self.peek(1) == ")" and w.literal and re.match(r"^[A-Za-z_][\w-]*$", w.text):
                    w.text += "()"  # a function definition: NAME()
                    self.i += 2
                    break
                if c == "(" and w.text.endswith("=") and w.literal and not w.quoted:
                    self.i += 1
                    sub = Lexer(self.s, self.line)
                    sub.i = self.i
                    w.array = [t[1] for t in sub.tokens(stop=")") if t[0] == "word"]
                    self.i, self.line = sub.i, sub.line
                    continue
                break
            if c == "\\":
                w.text += self.peek(1)
                self.i += 2
            elif c == "'":
                end = self.s.find("'", self.i + 1)
                end = len(self.s) if end < 0 else end
                part = self.s[self.i + 1:end]
                self.line += part.count("\n")
                w.text += part
                w.quoted += part
                self.i = end + 1
            elif c == '"':
                self.i += 1
                start = len(w.text)
                while self.i < len(self.s) and self.peek() != '"':
                    d = self.peek()
                    if d == "\\":
                        w.text += self.peek(1)
                        self.i += 2
                    elif d == "$":
                        self.dollar(w)
                    elif d == "`":
                        self.i += 1
                        self.substitution(w, "`")
                    else:
                        if d == "\n":
                            self.line += 1
                        w.text += d
                        self.i += 1
                w.quoted += w.text[start:]
                self.i += 1
            elif c == "$":
                self.dollar(w)
            elif c == "`":
                self.i += 1
                self.substitution(w, "`")
            else:
                w.text += c
                self.i += 1
        return w


class ShellScan:
    """Walks token lists and records (line, command) for each command word."""

    def __init__(self, busybox):
        self.busybox = busybox
        self.found = []          # (line, name, guest)
        self.functions = set()
        self.arrays = {}         # NAME -> first element word of NAME=(...)
        self.array_calls = set()
        self.c_vars = set()      # NAME in bash -c "$NAME"
        self.assigned = {}       # NAME -> the quoted value of NAME='...'
        self.heredocs = []

    def scan_text(self, text, line=1):
        lx = Lexer(text, line)
        toks = lx.tokens()
        self.heredocs += lx.heredocs
        self.walk(toks)

    def record(self, w):
        name = w.text
        if name.startswith("/"):
            name = os.path.basename(name)
            self.found.append((w.line, name, False))  # an absolute path runs the machine's file
            return
        if "/" in name:
            return  # a relative path: one of the project's scripts or a file it built
        self.found.append((w.line, name, self.busybox))

    def walk(self, toks):
        expect, mode, prefix, after_cmd = True, None, False, None
        for kind, val, line in toks:
            if kind == "word":
                for sub in val.subs:
                    self.walk(sub)
            if kind == "op":
                if val in ("\n", ";", "&", "&&", "||", "|", "|&", "("):
                    expect, prefix, after_cmd = True, False, None
                    if mode == "for":
                        mode = None
                elif val == ";;":
                    expect, mode, after_cmd = False, "case_pattern", None
                elif val == ")":
                    if mode == "case_pattern":
                        mode, expect = None, True
                    else:
                        expect = False
                elif val in (">", ">>", "<", ">&", "<&", "&>"):  # (a here-document's delimiter is the lexer's)
                    mode = "redirect_target" if mode is None else mode
                continue
            w = val
            if mode == "redirect_target":
                mode = None
                continue
            if mode == "case_in":
                if w.text == "in":
                    mode, expect = "case_pattern", False
                continue
            if mode == "case_pattern":
                if w.text == "esac":
                    mode, expect = None, False
                continue
            if mode == "for":
                if w.text == "do":
                    mode, expect = None, True
                continue
            if after_cmd is not None:
                after_cmd.append(w)
                self.arguments(after_cmd)
                continue
            if not expect:
                continue
            t = w.text
            if w.literal and w.array is not None and t.endswith("="):
                name = t[:-1]
                if w.array and w.array[0].literal:
                    self.arrays[name] = w.array[0]
                continue
            if w.literal and re.match(r"^[A-Za-z_][A-Za-z0-9_]*(\[[^]]*\])?=", t):
                name, value = t.split("=", 1)
                self.assigned[name] = (w.line, w.quoted or value)
                continue
            if not w.literal:
                expect = False  # "$tool" ...: a program passed in, not a name to look up
                continue
            if t in ("case",):
                mode = "case_in"
                continue
            if t in ("for", "select"):
                mode = "for"
                continue
            if t in KEYWORDS or t in ("fi", "done", "esac"):
                expect = t not in ("fi", "done", "esac", "}")
                continue
            if t.endswith("()"):
                self.functions.add(t[:-2])
                expect = True  # the body follows
                continue
            if re.match(r"^[\d.]+[smhd]?$", t):
                expect = prefix  # timeout 10 CMD, chrt -f 70 CMD
                continue
            if t.startswith("-") and prefix:
                continue
            self.record(w)
            prefix = t in PREFIXES
            expect = prefix
            if t in ("bash", "sh", "trap"):
                after_cmd = [w]
        return

    def arguments(self, words):
        cmd = words[0].text
        args = words[1:]
        if cmd == "trap" and len(args) == 1 and args[0].quoted:
            self.scan_text(args[0].quoted, args[0].line)
        if cmd in ("bash", "sh") and len(args) == 2 and args[0].text == "-c":
            if args[1].literal:
                self.scan_text(args[1].quoted or args[1].text, args[1].line)


def shell_file_commands(path, text, scan):
    busybox = text.startswith("#!/bin/busybox")
    scan.busybox = busybox
    scan.functions.update(re.findall(r"^[ \t]*(?:function[ \t]+)?([A-Za-z_][\w-]*)[ \t]*\(\)", text, re.M))
    scan.scan_text(text)
    for name in re.findall(r'-c "\$\{?(\w+)\}?"', text):
        scan.c_vars.add(name)
    for name in re.findall(r'(?:^|[;&|(]|\$\()[ \t]*"\$\{(\w+)\[@\]\}"', text, re.M):
        scan.array_calls.add(name)
    scan.busybox = False


def python_file(path, text):
    """(line, kind, name): kind 'module' for imports outside the standard library, 'command' for
    programs the script runs by name."""
    out = []
    tree = ast.parse(text, path)
    here = os.path.dirname(path)
    for node in ast.walk(tree):
        mods = []
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            mods = [node.module]
        for m in mods:
            top = m.split(".")[0]
            if top in sys.stdlib_module_names or os.path.exists(os.path.join(here, top + ".py")):
                continue
            out.append((node.lineno, "module", top))
        if isinstance(node, ast.Call):
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if fname == "which" and node.args and isinstance(node.args[0], ast.Constant):
                out.append((node.lineno, "command", node.args[0].value))
            if fname in ("run", "Popen", "call", "check_call", "check_output") and node.args:
                for lst in ast.walk(node.args[0]):
                    if isinstance(lst, ast.List) and lst.elts and isinstance(lst.elts[0], ast.Constant) \
                            and isinstance(lst.elts[0].value, str) and not lst.elts[0].value.startswith("-"):
                        out.append((node.lineno, "command", lst.elts[0].value))
    return out


def cmake_file(text):
    """(line, kind, text): 'command' for find_program names and literal COMMAND words, 'shell'
    for the strings of COMMAND bash -c "..."."""
    out = []
    for m in re.finditer(r"find_program\(\s*\w+\s+(?:NAMES\s+)?([^)]*)\)", text):
        line = text.count("\n", 0, m.start()) + 1
        for word in m.group(1).split():
            if word in ("PATHS", "HINTS", "REQUIRED", "NO_DEFAULT_PATH", "DOC"):
                break
            out.append((line, "command", word))
    for m in re.finditer(r"COMMAND\s+([A-Za-z][\w.+-]*)", text):
        line = text.count("\n", 0, m.start()) + 1
        out.append((line, "command", m.group(1)))
    for m in re.finditer(r'COMMAND\s+bash\s+-c\s+"((?:[^"\\]|\\.)*)"', text, re.S):
        line = text.count("\n", 0, m.start()) + 1
        out.append((line, "shell", re.sub(r"\\(.)", r"\1", m.group(1))))
    return out


def setup_packages(path):
    text = open(path).read()
    m = re.search(r"^PACKAGES=\((.*?)^\)", text, re.S | re.M)
    if not m:
        raise SystemExit("check_commands_have_packages: %s has no PACKAGES=( ... ) list" % path)
    return {w for line in m.group(1).splitlines() for w in line.split("#")[0].split()}


def project_targets(root):
    names = set()
    for d, _, files in os.walk(root):
        if "/build" in d or "/.git" in d:
            continue
        if "CMakeLists.txt" in files:
            names.update(re.findall(r"add_executable\(\s*([\w.+-]+)", open(os.path.join(d, "CMakeLists.txt")).read()))
    return names


def files_to_scan(root):
    for top in ("tests", "scripts", ".ci", "cmake", "host_tools"):
        for d, dirs, files in os.walk(os.path.join(root, top)):
            dirs.sort()
            for f in sorted(files):
                p = os.path.join(d, f)
                if f.endswith(".py"):
                    yield p, "python"
                elif top == "host_tools":
                    continue
                elif f == "CMakeLists.txt" or f.endswith(".cmake"):
                    yield p, "cmake"
                elif f.endswith(".sh"):
                    yield p, "shell"
                else:
                    try:
                        head = open(p, "rb").read(40)
                    except OSError:
                        continue
                    if head.startswith(b"#!") and (b"sh" in head.split(b"\n")[0]):
                        yield p, "shell"


def dpkg_owners(commands):
    paths = {}
    for c in commands:
        for d in ("/usr/bin", "/usr/sbin", "/bin", "/sbin"):
            p = os.path.join(d, c)
            if os.path.lexists(p):
                paths.setdefault(c, []).append(p)
    flat = [p for ps in paths.values() for p in ps]
    owner = {}
    if flat:
        r = subprocess.run(["dpkg-query", "-S"] + flat, capture_output=True, text=True)
        for line in r.stdout.splitlines():
            pkg, _, p = line.partition(": ")
            owner[p.strip()] = pkg.split(":")[0].split(",")[0].strip()
    return paths, owner


def main():
    args = sys.argv[1:]
    without = None
    if "--without" in args:
        k = args.index("--without")
        if k + 1 >= len(args):
            print("check_commands_have_packages: --without needs a package name")
            return 2
        without = args[k + 1]
        del args[k:k + 2]
    if len(args) != 1 or not os.path.isdir(args[0]):
        print("usage: check_commands_have_packages.py SOURCE_DIR [--without PACKAGE]")
        return 2
    root = os.path.abspath(args[0])
    listed = setup_packages(os.path.join(root, "scripts", "setup"))
    if without:
        if without not in listed:
            print("check_commands_have_packages: --without %s: scripts/setup does not list it" % without)
            return 2
        listed.discard(without)
    targets = project_targets(root)

    uses = []  # (where, kind, name, guest)
    scan = ShellScan(False)
    for path, kind in files_to_scan(root):
        rel = os.path.relpath(path, root)
        text = open(path, errors="replace").read()
        if kind == "python":
            for line, k, name in python_file(path, text):
                uses.append(("%s:%d" % (rel, line), k, name, False))
        elif kind == "cmake":
            for line, k, v in cmake_file(text):
                if k == "command":
                    uses.append(("%s:%d" % (rel, line), "command", v, False))
                else:
                    sub = ShellScan(False)
                    sub.scan_text(v, line)
                    uses += [("%s:%d" % (rel, line), "command", n, False) for _, n, _ in sub.found]
                    scan.functions |= sub.functions
        else:
            before = len(scan.found)
            shell_file_commands(path, text, scan)
            for line, name, guest in scan.found[before:]:
                uses.append(("%s:%d" % (rel, line), "command", name, guest))
            # bash -c "$NAME": NAME's value is a script too
            for name in list(scan.c_vars):
                if name in scan.assigned:
                    line, value = scan.assigned.pop(name)
                    sub = ShellScan(text.startswith("#!/bin/busybox"))
                    sub.scan_text(value, line)
                    uses += [("%s:%d" % (rel, l), "command", n, g) for l, n, g in sub.found]
            for name in list(scan.array_calls):
                if name in scan.arrays:
                    w = scan.arrays.pop(name)
                    uses.append(("%s:%d" % (rel, w.line), "command", w.text, False))
            for line, body in scan.heredocs:
                for k, row in enumerate(body.splitlines()):
                    m = re.match(r"^\s*(?:import|from)\s+([A-Za-z_]\w*)", row)
                    if m and m.group(1) not in sys.stdlib_module_names:
                        uses.append(("%s:%d" % (rel, line + k + 1), "module", m.group(1), False))
            scan.heredocs = []
    for _, k, name, _ in list(uses):
        if k == "module":
            for extra in IMPLIED_MODULES.get(name, []):
                uses.append(("(imported by %s)" % name, "module", extra, False))

    uses = list(dict.fromkeys(uses))
    problems, ok = [], {}
    need_dpkg = {}
    for where, kind, name, guest in uses:
        if kind == "command":
            if name in scan.functions or name in SHELL_BUILTINS or name in targets:
                continue
            entry = BUSYBOX if guest else COMMANDS.get(name)
            if entry is None:
                problems.append("%s calls '%s', which the table of commands in %s does not know: "
                                "add it with its Debian package (and the package to scripts/setup)"
                                % (where, name, os.path.relpath(__file__, root)))
                continue
        else:
            entry = MODULES.get(name)
            if entry is None:
                problems.append("%s imports the Python module '%s', which the table of modules in %s "
                                "does not know: add it with its Debian package" % (where, name,
                                                                                   os.path.relpath(__file__, root)))
                continue
            if entry[0] is None:
                continue
        pkg, via = entry
        if pkg in listed or pkg in ESSENTIAL or pkg in REQUIRED or (via and via in listed):
            ok.setdefault((kind, name, pkg), (via, where))
            if kind == "command" and not guest:
                need_dpkg[name] = pkg
            continue
        problems.append("%s %s '%s' from the Debian package %s, which scripts/setup does not install"
                        % (where, "calls" if kind == "command" else "imports", name, via or pkg))

    # The table against this machine: the file belongs to the package named, and it is installed.
    paths, owner = dpkg_owners(need_dpkg)
    for name, pkg in sorted(need_dpkg.items()):
        owners = {owner[p] for p in paths.get(name, []) if p in owner}
        if not paths.get(name):
            problems.append("'%s' (package %s) is not installed on this machine: run scripts/setup" % (name, pkg))
        elif owners and pkg not in owners:
            problems.append("the table says '%s' comes from %s, but dpkg says %s" % (name, pkg, ", ".join(sorted(owners))))
    for (kind, name, pkg) in sorted(ok):
        if kind == "module" and importlib.util.find_spec(name) is None:
            problems.append("the Python module '%s' (package %s) is not importable by %s: run scripts/setup"
                            % (name, pkg, sys.executable))

    for (kind, name, pkg), (via, where) in sorted(ok.items()):
        how = ("Essential" if pkg in ESSENTIAL else "Priority required" if pkg in REQUIRED and pkg not in listed
               else "via %s" % via if via and pkg not in listed else "scripts/setup")
        print("ok: %-8s %-20s %-24s (%s; first use %s)" % (kind, name, pkg, how, where))
    if without:
        named = [p for p in problems if "package %s," % without in p]
        if named:
            print("check_commands_have_packages: without %s the check fails as it must: %s" % (without, named[0]))
            return 0
        print("check_commands_have_packages: FAIL: without %s in scripts/setup the check still passes" % without)
        return 1
    for p in problems:
        print("check_commands_have_packages: FAIL: " + p)
    if problems:
        return 1
    print("check_commands_have_packages: %d commands and %d Python modules, each from a package scripts/setup "
          "installs or every Debian system has" % (sum(1 for k in ok if k[0] == "command"),
                                                   sum(1 for k in ok if k[0] == "module")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
