"""The whole LGPF graph on top of the four packages: its one description (graph), its processes and
lgpf-up (processes, monitor, up), deployment on robot hosts, bags and replay, and the launch files and
parameter files of every node."""
