#!/usr/bin/env bash
# Re-makes data/orb_vocabulary.bin, the ORB vocabulary of place recognition,
# from images that are none of the evaluation sequences: the 91 sample images
# of Debian's opencv-doc package (examples/data: photos, paintings, aerial
# views, chessboards, text), downloaded with apt (not installed).
#   bash tools/train_vocabulary.sh [OUT=data/orb_vocabulary.bin]
# Needs build/tools/slamdb_vocab. The result is identical for the same
# opencv-doc version (4.6.0+dfsg-12 made the shipped file).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-data/orb_vocabulary.bin}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && apt-get download opencv-doc > /dev/null)
dpkg-deb -x "$work"/opencv-doc_*.deb "$work/x"
echo "train_vocabulary.sh: opencv-doc $(dpkg-deb -f "$work"/opencv-doc_*.deb Version)"
build/tools/slamdb_vocab --images "$work/x/usr/share/doc/opencv-doc/examples/data" \
  --out "$out" --features 2000 --branching 10 --levels 5 --seed 0
sha256sum "$out"
