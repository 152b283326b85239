#!/usr/bin/env bash
# A static ffmpeg for the GPU machine, whose image has none (benches/gpu.sh's `demo` part decodes
# the Pose2Sim demo's videos): Debian 12's own ffmpeg source (5.1.9, the version CI and this
# machine run), configured with only what `video.rs` asks of it (the file and pipe protocols, the
# mov/matroska/avi demuxers, H.264/HEVC/MPEG-4/MJPEG/VP9 decoding, rawvideo out, swscale), its
# assembly kept. About 7 MB, 2.7 MB gzipped; some 5 minutes on two cores.
#   bash benches/static_ffmpeg.sh   ->   .dev/ffmpeg.gz
set -eu
root=$(git rev-parse --show-toplevel)
work=$(mktemp -d)
cd "$work"
if ! grep -rqs "deb-src" /etc/apt/sources.list /etc/apt/sources.list.d/; then
  printf 'Types: deb-src\nURIs: http://deb.debian.org/debian\nSuites: bookworm\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
    >/etc/apt/sources.list.d/vk-posetrack-src.sources
  apt-get update -qq
fi
command -v nasm >/dev/null || apt-get install -y -qq nasm
apt-get source --download-only ffmpeg
tar xf ffmpeg_*.orig.tar.xz
cd ffmpeg-*/
./configure --disable-everything --disable-doc --disable-network --disable-autodetect --enable-static --disable-shared \
  --extra-ldflags=-static --enable-protocol=file,pipe --enable-demuxer=mov,matroska,avi \
  --enable-decoder=h264,hevc,mpeg4,mjpeg,vp9 --enable-parser=h264,hevc,mpeg4video,vp9 --enable-muxer=rawvideo \
  --enable-encoder=rawvideo --enable-filter=scale,format,null,anull,aresample,aformat --enable-swscale \
  --enable-swresample --disable-ffplay --disable-ffprobe >/dev/null
make -j"$(nproc)" >/dev/null
mkdir -p "$root/.dev"
gzip -9 -c ffmpeg >"$root/.dev/ffmpeg.gz"
ls -l "$root/.dev/ffmpeg.gz"
