#!/bin/sh
# /usr/bin/vio-can-monitor: the monitor installed in /usr/share/vio-firmware/, with the installed DBC
# as its default (a --dbc given on the command line comes later and wins).
exec python3 /usr/share/vio-firmware/vio-can-monitor --dbc /usr/share/vio-firmware/vio.dbc "$@"
