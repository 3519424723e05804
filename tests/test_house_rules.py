"""House rules the code keeps: no function or method outside tests/ runs over MAX_FUNCTION_LINES lines, the
tests' folders mirror the package tree (each test file sits in the folder of what it tests), and every relative
link of the README and docs/ names a file and heading that exist."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("gazeexport", "gan", "rigs", "benchmarks", "examples")
MAX_FUNCTION_LINES = 60
SHARED = ("helpers", "clients")  # tests/ folders of what tests share, not of a package


def long_functions(root: Path, limit: int = MAX_FUNCTION_LINES) -> list[str]:
    """'LINES PATH:LINE NAME' for every function (nested ones and methods too) in the Python files under
    ``root``'s FOLDERS whose definition, from its ``def`` line to its last line, spans over ``limit`` lines."""
    found = []
    for folder in FOLDERS:
        for path in sorted((root / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    lines = node.end_lineno - node.lineno + 1
                    if lines > limit:
                        found.append(f"{lines} {path.relative_to(root)}:{node.lineno} {node.name}")
    return found


def test_no_function_outside_tests_is_over_the_limit():
    assert long_functions(ROOT) == []


def test_the_check_finds_a_long_method_and_passes_one_at_the_limit(tmp_path):
    (tmp_path / "gan").mkdir()
    fits = "def fits():\n" + "".join(f"    x{k} = {k}\n" for k in range(MAX_FUNCTION_LINES - 1))
    over = "class C:\n    def over(self):\n" + "".join(f"        x{k} = {k}\n" for k in range(MAX_FUNCTION_LINES))
    (tmp_path / "gan" / "module.py").write_text(fits + "\n\n" + over)
    assert long_functions(tmp_path) == [f"{MAX_FUNCTION_LINES + 1} gan/module.py:{MAX_FUNCTION_LINES + 4} over"]


def unmirrored_tests(root: Path) -> list[str]:
    """The test files under ``root``/tests whose folder is not a folder of the project (tests/gan/events/x.py
    needs gan/events/), outside the shared folders and the root's project-wide tests."""
    tests = root / "tests"
    found = []
    for path in sorted(tests.rglob("test_*.py")):
        folder = path.parent.relative_to(tests)
        if folder.parts and folder.parts[0] not in SHARED and not (root / folder).is_dir():
            found.append(str(path.relative_to(root)))
    return found


def test_the_tests_mirror_the_package_tree(tmp_path):
    assert unmirrored_tests(ROOT) == []
    (tmp_path / "gan" / "events").mkdir(parents=True)
    for folder in ("tests/gan/events", "tests/gan/evnts"):
        (tmp_path / folder).mkdir(parents=True)
        (tmp_path / folder / "test_x.py").write_text("")
    assert unmirrored_tests(tmp_path) == ["tests/gan/evnts/test_x.py"]


LINK = re.compile(r"\]\(([^)\s]+)\)")


def heading_anchor(heading: str) -> str:
    """The anchor GitHub gives a markdown heading: lower case, punctuation but ``-`` and ``_`` dropped, spaces
    as ``-``."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def broken_links(root: Path) -> list[str]:
    """'FILE: TARGET' for every relative link of the README and docs/*.md whose file or heading is missing."""
    pages = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    anchors = {
        page.resolve(): {
            heading_anchor(line.lstrip("#")) for line in page.read_text().splitlines() if line.startswith("#")
        }
        for page in pages
    }
    found = []
    for page in pages:
        for target in LINK.findall(page.read_text()):
            if "://" in target or target.startswith("mailto:"):
                continue
            path, _, anchor = target.partition("#")
            linked = (page.parent / path).resolve() if path else page.resolve()
            if not linked.exists() or (anchor and anchor not in anchors.get(linked, set())):
                found.append(f"{page.relative_to(root)}: {target}")
    return found


def test_the_documentation_links_resolve(tmp_path):
    assert broken_links(ROOT) == []
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "a.md").write_text("# A page\n\n## Its `part` (two)\n")
    (tmp_path / "README.md").write_text(
        "[ok](docs/a.md#its-part-two) [gone](docs/b.md) [no heading](docs/a.md#three)\n"
    )
    assert broken_links(tmp_path) == ["README.md: docs/b.md", "README.md: docs/a.md#three"]
