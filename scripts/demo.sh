#!/usr/bin/env bash
# The demo: the small hopper discharge of SPEC §6 (64 spheres), then the shapes of the study.
set -euo pipefail
tridem="$1"
out="$2"
mkdir -p "$out"

echo "== a small hopper discharge (scenarios/hopper_small.toml): 64 wood spheres, square funnel"
"$tridem" check scenarios/hopper_small.toml
"$tridem" run scenarios/hopper_small.toml --out "$out/hopper_small"

echo
echo "== a 20-triangle granulate with the volume of an 11.1 mm sphere (SPEC §6)"
"$tridem" mesh-gen granulate --radius 0.005544 --triangles 20 --volume 7.142857e-7 --seed 7 \
  -o "$out/granulate.stl"
"$tridem" mesh-info "$out/granulate.stl" --density 700

echo
echo "tridem demo: results in $out/hopper_small/ — summary.json, traces.csv, final.png, and"
echo "snapshot.pvd (open it in ParaView; Glyph the spheres by 'diameter', scale factor 1)."
echo "Inspect any STL/OBJ with: $tridem mesh-info FILE"
