#!/usr/bin/env bash
# The demo: a short hopper discharge of SPEC §6 (64 spheres) with its pictures, the same funnel
# with spheres and granulates side by side (a small `tridem study symmetry`), then a granulate.
set -euo pipefail
tridem="$1"
out="$2"
mkdir -p "$out"

echo "== a small hopper discharge (scenarios/hopper_small.toml): 64 wood spheres, square funnel"
"$tridem" check scenarios/hopper_small.toml
"$tridem" run scenarios/hopper_small.toml --out "$out/hopper_small" --set output.png_every=0.25

echo
echo "== spheres and 10-triangle granulates of the same volumes through the same funnel"
echo "   (the hopper study of SPEC §6 in small: 27 particles each, one seed)"
"$tridem" study symmetry --particles 27 --seeds 1 --variants sphere,triangle --end-time 2 \
  --out "$out/study" > "$out/study.md"

echo
echo "== a 20-triangle granulate with the volume of an 11.1 mm sphere (SPEC §6)"
"$tridem" mesh-gen granulate --radius 0.005544 --triangles 20 --volume 7.142857e-7 --seed 7 \
  -o "$out/granulate.stl"
"$tridem" mesh-info "$out/granulate.stl" --density 700

echo
echo "tridem demo: results in $out/"
echo "  hopper_small/  summary.json, hopper.csv (discharge curve, energy budget), final.png and"
echo "                 frame_*.png (pictures every 0.25 s), snapshot.pvd (open it in ParaView;"
echo "                 Glyph the spheres by 'diameter', scale factor 1)"
echo "  study/         symmetry.md (the table), piles.png (the final piles side by side),"
echo "                 histograms.png (the particles' x positions), one folder per run"
echo "Inspect any STL/OBJ with: $tridem mesh-info FILE"
