#!/usr/bin/env python3
"""The folders are layers: checks the graph of #include "..." between the project's folders.

  tools/check_layers.py [--graph]

Every quoted include of a project file is resolved to the file it names: a public header
by its path under a folder's include/ ("shadelab/core/state.h"), an internal header by
its bare name elsewhere in a layer's folder ("thread_pool.h"), a test's or tool's own header next to
it. Fails, naming the files, when:
  - an include names no project file, or a bare name is in two layers' folders;
  - an installed header (under a folder's include/) includes an internal one;
  - a folder includes one that LAYERS does not list below it;
  - the folders' graph has a cycle.
The build enforces the stages' part with include paths: each stage's target, and the
ray cast, see the internals of the folders below them only, so such an include does not
compile; the libraries on the pipeline see its public headers, which LAYERS narrows
further. This names the offending line either way. --graph prints the graph.
"""
import argparse
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent

# Each folder with the folders it may include, lowest first. Tests, tools, benchmarks and
# examples are leaves; examples build against the installed package, so they see the
# installed headers only.
LAYERS = {
    "core": [],
    "geometry": ["core"],
    "raster": ["geometry", "core"],
    "fragment": ["raster", "geometry", "core"],
    "pipeline": ["fragment", "raster", "geometry", "core"],
    "shaders_cpp": ["core"],
    "mesh": ["core"],
    "scene": ["pipeline", "shaders_cpp", "mesh", "core"],
    "crosscheck": ["scene", "pipeline", "shaders_cpp", "mesh", "geometry", "core"],
    "gl": [],
}
LEAVES = ["tools", "bench", "tests", "examples"]
SOURCES = (".h", ".cpp")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)


def project_files():
    for folder in list(LAYERS) + LEAVES:
        for path in sorted((ROOT / folder).rglob("*")):
            if path.suffix in SOURCES and path.is_file():
                yield folder, path


def index_headers():
    """Public headers by their include path, internal ones (a layer's others) by bare name."""
    public, internal, problems = {}, {}, []
    for folder, path in project_files():
        if path.suffix != ".h":
            continue
        relative = path.relative_to(ROOT / folder)
        if relative.parts[0] == "include":
            public[str(pathlib.PurePosixPath(*relative.parts[1:]))] = (folder, path)
        elif folder in LAYERS:
            if path.name in internal:
                problems.append(f"{path.relative_to(ROOT)}: internal header name also in "
                                f"{internal[path.name][1].relative_to(ROOT)}")
            internal[path.name] = (folder, path)
    return public, internal, problems


def resolve(include, including, public, internal):
    """(folder, path, is_public) of what `include` in file `including` names, or None."""
    if include in public:
        return public[include] + (True,)
    if include == "shadelab/version.h":  # generated into the build tree, installed
        return ("core", None, True)
    # A header beside the including file, or a test's helper at the top of tests/.
    beside = including.parent / include
    if not beside.is_file() and including.is_relative_to(ROOT / "tests"):
        beside = ROOT / "tests" / include
    if beside.is_file():
        folder = beside.relative_to(ROOT).parts[0]
        return (folder, beside, beside.relative_to(ROOT / folder).parts[0] == "include")
    if include in internal:
        return internal[include] + (False,)
    return None


def find_cycle(graph):
    state = {}

    def visit(node, stack):
        state[node] = "open"
        for successor in sorted(graph.get(node, ())):
            if state.get(successor) == "open":
                return stack[stack.index(successor):] + [successor]
            if successor not in state:
                cycle = visit(successor, stack + [successor])
                if cycle:
                    return cycle
        state[node] = "done"
        return None

    for node in sorted(graph):
        if node not in state:
            cycle = visit(node, [node])
            if cycle:
                return cycle
    return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graph", action="store_true", help="print the folders' graph")
    options = parser.parse_args()
    public, internal, problems = index_headers()
    graph = {}
    for folder, path in project_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        is_public = path.relative_to(ROOT / folder).parts[0] == "include"
        for number, include in ((text.count("\n", 0, m.start()) + 1, m.group(1))
                                for m in INCLUDE.finditer(text)):
            where = f"{path.relative_to(ROOT)}:{number}"
            target = resolve(include, path, public, internal)
            if target is None:
                problems.append(f'{where}: #include "{include}" names no file of the project')
                continue
            target_folder, _, target_public = target
            if folder == "examples" and not target_public:
                problems.append(f'{where}: an example includes "{include}", which is not '
                                "installed")
            if is_public and not target_public:
                problems.append(f'{where}: installed header includes internal "{include}"')
            if target_folder == folder:
                continue
            graph.setdefault(folder, set()).add(target_folder)
            if folder in LAYERS and target_folder not in LAYERS[folder]:
                problems.append(f'{where}: {folder}/ includes "{include}" of {target_folder}/, '
                                f"which is not below it (LAYERS: {', '.join(LAYERS[folder])})")
    cycle = find_cycle(graph)
    if cycle:
        problems.append("the folders include each other in a cycle: " + " -> ".join(cycle))
    if options.graph:
        for folder in sorted(graph):
            print(f"{folder} -> {', '.join(sorted(graph[folder]))}")
    for problem in problems:
        print(problem, file=sys.stderr)
    if problems:
        return 1
    print(f"layers: {len(graph)} folders include others, no cycle, every include below its "
          f"folder; {len(public)} installed headers include installed headers only")
    return 0


if __name__ == "__main__":
    sys.exit(main())
