#!/usr/bin/env bash
# The demo until the hopper exists: generate the shapes of the hopper study and inspect them.
set -euo pipefail
tridem="$1"
out="$2"
mkdir -p "$out"

echo "== a 20-triangle granulate with the volume of an 11.1 mm sphere (SPEC §6)"
"$tridem" mesh-gen granulate --radius 0.00555 --triangles 20 --volume 7.1619e-7 --seed 7 \
  -o "$out/granulate.stl"
"$tridem" mesh-info "$out/granulate.stl" --density 700

echo
echo "== the hopper funnel of SPEC §6"
"$tridem" mesh-gen hopper --top-width 0.2 --outlet-width 0.05 --height 0.1333 \
  --wall-thickness 0.005 -o "$out/hopper.stl"
"$tridem" mesh-info "$out/hopper.stl" --density 700

echo
echo "== the floor plate and an icosphere"
"$tridem" mesh-gen plate --width 0.32 --depth 0.32 --thickness 0.005 -o "$out/floor.stl"
"$tridem" mesh-gen icosphere --radius 0.00555 --subdivisions 2 -o "$out/icosphere.obj"
"$tridem" mesh-info "$out/icosphere.obj" --density 700 --json

echo
echo "tridem demo: meshes written to $out/ (granulate.stl, hopper.stl, floor.stl, icosphere.obj);"
echo "open them in ParaView, or inspect any STL/OBJ with: $tridem mesh-info FILE"
