"""The base host's Fast DDS discovery server (docs/DEPLOYMENT.md, DDS across hosts): Fast DDS'
fast-discovery-server as server 0 on a UDP port, configured by config/discovery_server.xml, started only
once that profile's lease has run out since this command began. A client that still holds the lease of a
server that died keeps the dead server's discovery state and does not rediscover through a new one with the
same identity (Fast DDS 2.14); waiting out the lease makes every restart of the base a fresh server to every
client. SIGINT or SIGTERM while it waits ends it with status 0; after that the server's own (0 on either).

    python -m lgpf_bringup.discovery_server [--port 11811] [--address 0.0.0.0] [--profile FILE]
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

NS = {"dds": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def lease_s(profile: Path) -> float:
    """The server's lease duration in the Fast DDS XML profile (seconds)."""
    lease = ET.parse(profile).getroot().find(".//dds:discovery_config/dds:leaseDuration", NS)
    if lease is None:
        raise ValueError(f"{profile}: no discovery_config/leaseDuration")
    return float(lease.findtext("dds:sec", "0", NS)) + float(lease.findtext("dds:nanosec", "0", NS)) * 1e-9


def main(argv=None) -> int:
    from lgpf_bringup.deployment import DISCOVERY_PORT, DISCOVERY_SERVER_ID, server_profile
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, default=DISCOVERY_PORT)
    ap.add_argument("--address", default="0.0.0.0", help="the address it listens on (0.0.0.0: every address)")
    ap.add_argument("--profile", type=Path, default=None, help="Fast DDS XML profile (config/discovery_server.xml)")
    ap.add_argument("--executable", default="fast-discovery-server")
    args = ap.parse_args(argv)
    profile = args.profile or server_profile()
    wait = lease_s(profile) + 1.0
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    print(f"discovery server {DISCOVERY_SERVER_ID} on UDP {args.address}:{args.port} in {wait:.0f} s (after its "
          f"lease, so that clients of an earlier server have dropped it)", flush=True)
    deadline = time.monotonic() + wait
    while not stop and time.monotonic() < deadline:
        time.sleep(0.05)
    if stop:
        return 0
    argv = [args.executable, "-i", str(DISCOVERY_SERVER_ID), "-l", args.address, "-p", str(args.port),
            "-x", str(profile)]
    try:
        os.execvp(argv[0], argv)
    except OSError as error:
        print(f"discovery server: cannot run {argv[0]}: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
