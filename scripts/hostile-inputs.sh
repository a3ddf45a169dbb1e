#!/usr/bin/env bash
# The hostile inputs of issue 19, run through the release `meshcolors` binary one process each,
# with the exit code, wall time and peak RSS (GNU time) of every case and the first line the
# command printed on stderr. A measurement, not a test: the tests that assert each refusal are
# asset/tests/hostile.rs, cli/tests/hostile_assets.rs, cli/tests/outputs.rs and
# core/tests/file_hostile.rs. Needs /usr/bin/time, python3 and mkfifo.
#
#   bash scripts/hostile-inputs.sh [path/to/meshcolors]   (default: this checkout's, built)
#
# Prints one Markdown row per case: class | case | exit | seconds | max RSS MB | message.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
if [ $# -ge 1 ]; then
  bin=$(realpath "$1")
else
  # Built (or brought up to date) here, so that the table is of the code checked out.
  cargo build --release -q -p meshcolors-cli
  bin=$(realpath target/release/meshcolors)
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/a" "$work/shared"

python3 - "$work" <<'EOF'
import json, struct, sys, zlib, os
w = sys.argv[1]; a = os.path.join(w, "a")
tri = struct.pack('<9f', 0,0,0, 1,0,0, 0,1,0) + struct.pack('<4H', 0,1,2,0)
open(os.path.join(a, "tri.bin"), "wb").write(tri)
def doc(uri, images=None, edit=None):
    d = {"asset": {"version": "2.0"}, "buffers": [{"byteLength": 44, "uri": uri}],
         "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                         {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
         "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                       {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
         "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
         "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0}
    if images:
        d["images"] = [{"uri": images}]; d["textures"] = [{"source": 0}]
        d["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        d["meshes"][0]["primitives"][0]["material"] = 0
    if edit: edit(d)
    return json.dumps(d)
def put(name, text): open(os.path.join(a, name), "w").write(text)
for name, uri in [("passwd", "/etc/passwd"), ("dotdot", "../../../../etc/passwd"),
                  ("pct", "..%2F..%2F..%2F..%2Fetc%2Fpasswd"), ("environ", "/proc/self/environ"),
                  ("fileuri", "file:///etc/passwd"), ("link", "link.bin"),
                  ("zero", "zero.bin"), ("urandom", "urandom.bin"), ("procfile", "environ.bin")]:
    put(name + ".gltf", doc(uri))
put("img-abs.gltf", doc("tri.bin", "/etc/passwd"))
put("img-up.gltf", doc("tri.bin", "../shared/x.png"))
def e1(d): d["bufferViews"][0]["byteOffset"] = 2**64 - 16
def e2(d): d["accessors"][0]["byteOffset"] = 2**64 - 1
def e3(d): d["accessors"][0]["sparse"] = {"count": 1, "indices": {"bufferView": 1, "byteOffset": 2**64 - 16, "componentType": 5123}, "values": {"bufferView": 0}}
for n, e in [("viewoffset", e1), ("accoffset", e2), ("sparseoffset", e3)]:
    put(n + ".gltf", doc("tri.bin", edit=e))
put("v1.gltf", json.dumps({"asset": {"version": "1.0"}, "meshes": {"m": {"primitives": []}}}))
j = json.dumps({"asset": {"version": "2.0"}}).encode(); j += b" " * (-len(j) % 4)
for n in (12, 13):
    open(os.path.join(a, f"len{n}.glb"), "wb").write(b"glTF" + struct.pack("<II", 2, n) + struct.pack("<I", len(j)) + b"JSON" + j)
def png(wd, ht):
    ihdr = struct.pack(">IIBBBBB", wd, ht, 8, 6, 0, 0, 0)
    c = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
    return b"\x89PNG\r\n\x1a\n" + c(b"IHDR", ihdr) + c(b"IDAT", zlib.compress(b"\0" * 8)) + c(b"IEND", b"")
open(os.path.join(a, "huge.png"), "wb").write(png(40000, 40000))
put("png.gltf", doc("tri.bin", "huge.png"))
# A baseline JPEG header claiming 65000 x 65000 (SOF0), one 8x8 block of entropy data.
sof = b"\xff\xc0" + struct.pack(">HBHHB", 11, 8, 65000, 65000, 1) + b"\x01\x11\x00"
dqt = b"\xff\xdb" + struct.pack(">H", 67) + b"\x00" + b"\x01" * 64
dht = b"\xff\xc4" + struct.pack(">H", 31) + b"\x00" + bytes([0,1,5,1,1,1,1,1,1,0,0,0,0,0,0,0]) + bytes(range(12))
dht2 = b"\xff\xc4" + struct.pack(">H", 31) + b"\x10" + bytes([0,1,5,1,1,1,1,1,1,0,0,0,0,0,0,0]) + bytes(range(12))
sos = b"\xff\xda" + struct.pack(">HB", 8, 1) + b"\x01\x00" + b"\x00\x3f\x00"
open(os.path.join(a, "huge.jpg"), "wb").write(b"\xff\xd8" + dqt + sof + dht + dht2 + sos + b"\x00" * 15000 + b"\xff\xd9")
put("jpg.gltf", doc("tri.bin", "huge.jpg"))
obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n"
put("mtllib-abs.obj", "mtllib /etc/passwd\n" + obj)
put("mtllib-fifo.obj", "mtllib pipe.mtl\n" + obj)
put("mapkd-abs.mtl", "newmtl m\nmap_Kd /etc/passwd\n"); put("mapkd-abs.obj", "mtllib mapkd-abs.mtl\n" + obj)
put("mapkd-up.mtl", "newmtl m\nmap_Kd ../shared/x.png\n"); put("mapkd-up.obj", "mtllib mapkd-up.mtl\n" + obj)
put("mapkd-zero.mtl", "newmtl m\nmap_Kd zero.bin\n"); put("mapkd-zero.obj", "mtllib mapkd-zero.mtl\n" + obj)
put("mapkd-png.mtl", "newmtl m\nmap_Kd huge.png\n"); put("mapkd-png.obj", "mtllib mapkd-png.mtl\n" + obj)
put("big.mtl", "newmtl m\nKd 0.5 0.5 0.5\n" * 40000)
put("bigrepeat.obj", "mtllib big.mtl\n" * 20000 + obj)
EOF
cd "$work/a"
ln -s /etc/passwd link.bin
ln -s /dev/zero zero.bin
ln -s /dev/urandom urandom.bin
ln -s /proc/self/environ environ.bin
ln -s /dev/zero zero.obj
mkfifo pipe.mtl
cp "$work/a/huge.png" "$work/shared/x.png"

row() { # class, case, args...
  local class=$1 case=$2; shift 2
  local t="$work/time" e="$work/err"
  rm -f "$work/out.meshcolors"
  set +e
  timeout 20 /usr/bin/time -f '%e %M' -o "$t" "$bin" -q "$@" >/dev/null 2>"$e"
  local code=$?
  set -e
  read -r secs kb < <(tail -n 1 "$t") || { secs="-"; kb=0; }
  local msg
  msg=$(head -n 1 "$e" | cut -c1-160 | sed 's/|/\\|/g')
  printf '| %s | %s | %s | %s | %s | %s |\n' "$class" "$case" "$code" "$secs" \
    "$(awk -v k="$kb" 'BEGIN { printf "%.1f", k / 1024 }')" "$msg"
}
out="$work/out.meshcolors"
echo "| class | case | exit | s | max RSS MB | message |"
echo "|---|---|---|---|---|---|"
for c in passwd dotdot pct environ fileuri link img-abs img-up; do row paths "$c.gltf" bake "$c.gltf" -o "$out"; done
row paths "mtllib /etc/passwd" bake mtllib-abs.obj -o "$out"
row paths "map_Kd /etc/passwd" bake mapkd-abs.obj -o "$out"
row paths "map_Kd ../shared/x.png" bake mapkd-up.obj -o "$out"
for c in viewoffset accoffset sparseoffset v1; do row arithmetic "$c.gltf" bake "$c.gltf" -o "$out"; done
row arithmetic "GLB length 12" bake len12.glb -o "$out"
row arithmetic "GLB length 13" bake len13.glb -o "$out"
row images "PNG 40000x40000 (glTF)" bake png.gltf -o "$out"
row images "JPEG 65000x65000 (glTF)" bake jpg.gltf -o "$out"
row images "PNG 40000x40000 (map_Kd)" bake mapkd-png.obj -o "$out"
row images "PNG 40000x40000 allowed in ../shared" bake img-up.gltf -o "$out" --allow-read "$work/shared"
row devices "buffer -> /dev/zero" bake zero.gltf -o "$out"
row devices "buffer -> /dev/zero, --allow-read /dev" bake zero.gltf -o "$out" --allow-read /dev
row devices "buffer -> /dev/urandom, --allow-read /dev" bake urandom.gltf -o "$out" --allow-read /dev
row devices "buffer -> /proc/self/environ, --allow-read /proc" bake procfile.gltf -o "$out" --allow-read /proc
row devices "mtllib FIFO" bake mtllib-fifo.obj -o "$out"
row devices "map_Kd -> /dev/zero" bake mapkd-zero.obj -o "$out"
row devices "OBJ -> /dev/zero" bake zero.obj -o "$out"
row devices "mtllib big.mtl x 20000" bake bigrepeat.obj -o "$out" --resolution 1
mkfifo out.fifo
ln -s "$work/victim" out.link
echo victim >"$work/victim"
row outputs "-o FIFO" bake mtllib-abs.obj -o out.fifo
row outputs "-o /dev/null" bake mtllib-abs.obj -o /dev/null
row outputs "-o symlink to a file" bake mtllib-abs.obj -o out.link
row outputs "-o the input itself" bake mtllib-abs.obj -o ./mtllib-abs.obj
for f in "$root"/fuzz/regressions/file_reader/issue19-*; do
  row "file reader" "$(basename "$f")" info "$f"
done
exit 0
