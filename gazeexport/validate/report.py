"""Validation findings and their readable report."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

SEVERITIES = ("error", "warning", "info")


@dataclass(frozen=True)
class Finding:
    severity: str  # one of SEVERITIES
    source: str  # which checker said it, e.g. "Khronos glTF-Validator 2.0.0-dev.3.10"
    message: str


@dataclass
class FileReport:
    path: str
    findings: list[Finding] = field(default_factory=list)
    checkers: list[str] = field(default_factory=list)  # "name: what it checked" for each checker run

    def add(self, severity: str, source: str, message: str) -> None:
        self.findings.append(Finding(severity, source, message))

    def inherit(self, character: FileReport) -> None:
        """Errors and warnings that ``character``'s report also has become warnings inherited from it."""
        its_own = Counter((f.source, f.message) for f in character.findings)  # each of its findings covers one
        inherited = 0
        for k, finding in enumerate(self.findings):
            if finding.severity in ("error", "warning") and its_own[finding.source, finding.message] > 0:
                its_own[finding.source, finding.message] -= 1
                message = f"inherited from {character.path}: {finding.message}"
                self.findings[k] = Finding("warning", finding.source, message)
                inherited += 1
        self.checkers.append(f"a comparison with {character.path}: {inherited} findings inherited from it")

    def count(self, severity: str) -> int:
        return sum(finding.severity == severity for finding in self.findings)

    @property
    def ok(self) -> bool:
        return self.count("error") == 0

    def text(self) -> str:
        counts = ", ".join(f"{self.count(s)} {s}s" for s in SEVERITIES[:2])
        lines = [f"{self.path}: {'OK' if self.ok else 'FAILED'} ({counts})"]
        lines += [f"  ran {checker}" for checker in self.checkers]
        lines += [f"  {f.severity}: [{f.source}] {f.message}" for f in self.findings]
        return "\n".join(lines)
