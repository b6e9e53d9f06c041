#!/usr/bin/env bash
# Rebuilds the shipped scenes that icefall makes with its own commands (no Blender needed):
#   fractures/melting_cracked.dae     a half-melted cube, Voronoi-cracked, with a white core of bubbles
#   fractures/cornell_ice_water.dae   three melting ice cubes with bubbles on water, in a Cornell box
# each with its .materials.toml. (fractures/cube_cracked.dae is exported from real Blender by
# tools/blender_scenes.py; its bubbles are added by the command printed at the end of this script.)
# Usage: tools/make_shipped_scenes.sh [path/to/icefall]   (default: builds and uses target/release)
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -ge 1 ]]; then
  ICEFALL=$1
else
  cargo build --release --quiet
  ICEFALL=target/release/icefall
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p fractures

# --- melting_cracked: 5 cm cube, 70 % melted, 12 pieces, a dense core and a sparse spread ---
"$ICEFALL" shape melting-cube --size 0.05 --melt 0.7 --resolution 16 --seed 3 --stage -o "$tmp/melting.dae"
"$ICEFALL" fracture "$tmp/melting.dae" --pieces 12 --seed 5 -o "$tmp/melting_cracked.dae"
"$ICEFALL" bubbles "$tmp/melting_cracked.dae" -o fractures/melting_cracked.dae \
  --cloud 500,center,0.005 --cloud 150,center,0.018 --radius 0.0002..0.0009 --no-overlap --seed 7
cat > fractures/melting_cracked.materials.toml <<'TOML'
# What COLLADA cannot say about the materials of melting_cracked.dae (see src/scene/overrides.rs).
[ice]
kind = "rough-glass"
ior = 1.31                 # ice
alpha = 0.1                # Beckmann roughness: slightly frosted, melting faces
distribution = "beckmann"
color = [1.0, 1.0, 1.0]

[air]                      # the bubbles: 1.0 inside, the enclosing ice's 1.31 outside
kind = "glass"
ior = 1.0
color = [1.0, 1.0, 1.0]
TOML

# --- cornell_ice_water: the seed paper's Fig. 3 — ice cubes on water (glass, IOR 1.33) ---
"$ICEFALL" shape ice-on-water --cubes 3 --size 0.04 --melt 0.6 --resolution 14 --seed 11 -o "$tmp/water.dae"
"$ICEFALL" bubbles "$tmp/water.dae" -o "$tmp/water1.dae" --nodes 'IceCube.001' \
  --cloud 250,center,0.004 --cloud 80,center,0.012 --radius 0.0002..0.0008 --no-overlap --seed 21
"$ICEFALL" bubbles "$tmp/water1.dae" -o "$tmp/water2.dae" --nodes 'IceCube.002' \
  --cloud 250,center,0.004 --cloud 80,center,0.012 --radius 0.0002..0.0008 --no-overlap --seed 22
"$ICEFALL" bubbles "$tmp/water2.dae" -o fractures/cornell_ice_water.dae --nodes 'IceCube.003' \
  --cloud 250,center,0.004 --cloud 80,center,0.012 --radius 0.0002..0.0008 --no-overlap --seed 23
cat > fractures/cornell_ice_water.materials.toml <<'TOML'
# What COLLADA cannot say about the materials of cornell_ice_water.dae (see src/scene/overrides.rs).
[ice]
kind = "rough-glass"
ior = 1.31                 # ice
alpha = 0.1                # Beckmann roughness: slightly frosted, melting faces
distribution = "beckmann"
color = [1.0, 1.0, 1.0]

[water]                    # a thin slab of smooth water under the cubes
kind = "glass"
ior = 1.33
color = [1.0, 1.0, 1.0]

[air]                      # the bubbles
kind = "glass"
ior = 1.0
color = [1.0, 1.0, 1.0]
TOML

# cube_cracked.dae is exported by real Blender (tools/blender_scenes.py, a 0.8 m cube in 30 pieces);
# after each fresh export its white core of bubbles is added with (an input is never overwritten,
# hence the temporary file):
echo "for a freshly exported fractures/cube_cracked.dae, add its bubbles with:"
echo "  $ICEFALL bubbles fractures/cube_cracked.dae -o /tmp/cube_cracked.dae --cloud 600,center,0.08 --cloud 200,center,0.28 --radius 0.003..0.012 --no-overlap --seed 1 && mv /tmp/cube_cracked.dae fractures/cube_cracked.dae"
