#!/bin/sh
# povray-wrapper.sh SCENE.pov OUT.exr WIDTH HEIGHT: the worked example of an external renderer
# (tools/renderers/renderers.toml, README "External renderers"): POV-Ray on crosslight's SDL
# export, with the flags the povray oracle uses (oracles/povray/povray.cpp: no display, no
# pause, EXR output, no anti-aliasing: one ray through each pixel centre), in the work folder
# crosslight gives it, which is its current folder.
set -eu
[ $# -eq 4 ] || { echo "usage: povray-wrapper.sh SCENE.pov OUT.exr WIDTH HEIGHT" >&2; exit 2; }
exec povray -D "+I$1" "+O$2" +FE "+W$3" "+H$4" -A -UA +WT1 -P
