import zlib from 'node:zlib';

// Decode an 8-bit, non-interlaced PNG of color type 2 (RGB) or 6 (RGBA).
// Returns { width, height, channels: 4, data: Uint8Array (RGBA) }.
export function decodePng(buf) {
  const sig = [137, 80, 78, 71, 13, 10, 26, 10];
  for (let i = 0; i < 8; i++) if (buf[i] !== sig[i]) throw new Error('not a PNG');
  let off = 8, width = 0, height = 0, bitDepth = 0, colorType = 0, interlace = 0;
  const idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off);
    const type = buf.toString('latin1', off + 4, off + 8);
    const body = buf.subarray(off + 8, off + 8 + len);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4);
      bitDepth = body[8]; colorType = body[9]; interlace = body[12];
    } else if (type === 'IDAT') idat.push(body);
    else if (type === 'IEND') break;
    off += 12 + len; // len + type + body + crc
  }
  if (bitDepth !== 8 || (colorType !== 2 && colorType !== 6) || interlace !== 0)
    throw new Error(`unsupported PNG: depth=${bitDepth} color=${colorType} interlace=${interlace}`);
  const bpp = colorType === 6 ? 4 : 3;
  const stride = width * bpp;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  if (raw.length < height * (stride + 1)) throw new Error('truncated IDAT');
  const cur = new Uint8Array(height * stride);
  for (let y = 0; y < height; y++) {
    const ft = raw[y * (stride + 1)];
    const src = y * (stride + 1) + 1, dst = y * stride, prev = dst - stride;
    for (let x = 0; x < stride; x++) {
      const r = raw[src + x];
      const a = x >= bpp ? cur[dst + x - bpp] : 0;
      const b = y > 0 ? cur[prev + x] : 0;
      const c = x >= bpp && y > 0 ? cur[prev + x - bpp] : 0;
      let v;
      switch (ft) {
        case 0: v = r; break;
        case 1: v = r + a; break;
        case 2: v = r + b; break;
        case 3: v = r + ((a + b) >> 1); break;
        case 4: {
          const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
          v = r + (pa <= pb && pa <= pc ? a : pb <= pc ? b : c); break;
        }
        default: throw new Error(`bad filter type ${ft} on row ${y}`);
      }
      cur[dst + x] = v & 255;
    }
  }
  if (bpp === 4) return { width, height, channels: 4, data: cur };
  const out = new Uint8Array(width * height * 4);
  for (let i = 0, j = 0; i < cur.length; i += 3, j += 4) {
    out[j] = cur[i]; out[j + 1] = cur[i + 1]; out[j + 2] = cur[i + 2]; out[j + 3] = 255;
  }
  return { width, height, channels: 4, data: out };
}

// Per-channel (R,G,B) variance averaged, plus luminance variance & distinct color count.
export function pixelStats({ data }) {
  const n = data.length / 4;
  let s = [0, 0, 0], s2 = [0, 0, 0], ls = 0, ls2 = 0;
  const colors = new Set();
  for (let i = 0; i < data.length; i += 4) {
    for (let c = 0; c < 3; c++) { const v = data[i + c]; s[c] += v; s2[c] += v * v; }
    const l = 0.299 * data[i] + 0.587 * data[i + 1] + 0.114 * data[i + 2];
    ls += l; ls2 += l * l;
    if (colors.size < 100000) colors.add((data[i] << 16) | (data[i + 1] << 8) | data[i + 2]);
  }
  const varc = s.map((v, c) => s2[c] / n - (v / n) ** 2);
  return {
    mean: s.map(v => v / n),
    variance: (varc[0] + varc[1] + varc[2]) / 3,
    lumaVariance: ls2 / n - (ls / n) ** 2,
    distinctColors: colors.size,
  };
}
