"""Where a run's signing key comes from, and how it reaches the run's processes.

`runtime.signing.key: run` makes a fresh key per run and writes it, in hex and readable by the
owner only, to DIR/signing.key: an outside program of the run reads it from there. `key: env`
takes it from an environment variable, for outside programs that must know it before the run
starts. Either way the launcher hands it to its children in their environment (never on the
command line, where every user of the machine can read it).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..protocol.signing import Signing, key_from_env, new_key, parse_key

KEY_FILE = "signing.key"
CHILD_ENV = "TESTBED_RUN_SIGNING_KEY"


def key_problem(scn) -> str | None:
    """Why the scenario's key cannot be had before the run (None: it can)."""
    sg = scn.runtime.signing
    if not sg.enabled or sg.key != "env":
        return None
    try:
        key_from_env(sg.key_env)
    except ValueError as exc:
        return f"runtime.signing.key_env: {exc}"
    return None


def run_key(scn, out: Path) -> bytes | None:
    """The run's key (None when the run does not sign); with key: run, also DIR/signing.key."""
    sg = scn.runtime.signing
    if not sg.enabled:
        return None
    if sg.key == "env":
        return key_from_env(sg.key_env)
    key = new_key()
    path = Path(out) / KEY_FILE
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(key.hex() + "\n")
    return key


def signing_doc(scn) -> dict:
    """endpoints.json's "signing" entry."""
    sg = scn.runtime.signing
    if not sg.enabled:
        return {"required": False}
    where = {"key_file": KEY_FILE} if sg.key == "run" else {"key_env": sg.key_env}
    return {"required": True, **where, "window_s": sg.replay_window_s}


def child_signing(info) -> Signing | None:
    """In a child: its endpoint's Signing, from endpoints.json and the key the launcher passed."""
    if not info.signing.get("required"):
        return None
    return Signing(parse_key(os.environ.get(CHILD_ENV, ""), f"environment variable {CHILD_ENV}"), info.run_id,
                   float(info.signing["window_s"]))
