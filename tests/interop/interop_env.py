"""What the interop tests need before they can run, and their skip.

The peer under test is the `canopen` package (python-canopen), kept outside the repository in
../shared/interop/python-canopen next to the checkout (CI has it; a user's clone may not), or
where $AKFILC_PYTHON_CANOPEN says. It runs on Debian's python3-can. A test that cannot run
exits with SKIP (77, ctest's SKIP_RETURN_CODE) and says why.
"""

import os
import sys

SKIP = 77


def skip(why):
    print(f"SKIP: {why}", flush=True)
    sys.exit(SKIP)


def canopen_dir(source_dir):
    override = os.environ.get("AKFILC_PYTHON_CANOPEN")
    if override:
        return override
    return os.path.normpath(
        os.path.join(source_dir, "..", "shared", "interop", "python-canopen"))


def import_canopen(source_dir):
    """The canopen module, or a skip naming what is missing."""
    where = canopen_dir(source_dir)
    if not os.path.isfile(os.path.join(where, "canopen", "__init__.py")):
        skip(f"python-canopen is not at {where} (set AKFILC_PYTHON_CANOPEN to its folder)")
    try:
        import can  # noqa: F401  (python-can, Debian's python3-can)
    except ImportError as e:
        skip(f"python-can is not importable by {sys.executable} ({e}): apt-get install python3-can")
    sys.path.insert(0, where)
    import canopen
    return canopen


def require_interface(name):
    if not os.path.exists(f"/sys/class/net/{name}"):
        skip(f"no {name}: run through tools/vcan-vm")


def connect(canopen, interface):
    """A canopen Network on the SocketCAN interface, its socket buffer as large as candump's in
    the vcan tests (8 MiB): a stalled VM then delays this reader's frames instead of dropping them.
    """
    import socket
    network = canopen.Network()
    network.connect(interface="socketcan", channel=interface)
    rcvbufforce = getattr(socket, "SO_RCVBUFFORCE", 33)  # Linux's, which Python does not name
    try:
        network.bus.socket.setsockopt(socket.SOL_SOCKET, rcvbufforce, 8 << 20)
    except PermissionError:  # not root: as large as net.core.rmem_max allows
        network.bus.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    return network
