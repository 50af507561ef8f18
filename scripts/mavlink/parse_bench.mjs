// node-mavlink's parse rate on bench/mavlink_bench.cc's mix of packets (docs/results.md, beside
// skyfix's FrameParser): the stream is serialized by node-mavlink, then split and parsed
// (MavLinkPacketSplitter, MavLinkPacketParser) and each payload decoded, unsigned and signed with
// the signature checked by MavLinkPacketSignature.matches.
//
//   node DIR/parse_bench.mjs          # DIR: where scripts/mavlink/install.sh put the stand-in
import { PassThrough } from 'node:stream';
import { MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, MavLinkPacketSignature, common } from 'node-mavlink';

const key = MavLinkPacketSignature.key('bench');
function stream(sign) {
  const p = new MavLinkProtocolV2(1, 1, sign ? MavLinkProtocolV2.IFLAG_SIGNED : 0);
  const out = [];
  let seq = 0, ts = Date.now();
  const add = (m) => { let b = p.serialize(m, seq++ & 255); if (sign) b = p.sign(b, 1, key, ts++); out.push(b); };
  for (let i = 0; i < 20000; i++) {
    const imu = new common.HighresImu();
    imu.timeUsec = BigInt(1000000 + i * 1250); imu.xacc = 0.01 * i; imu.zacc = -9.81; imu.xgyro = 0.001 * i; imu.fieldsUpdated = 0x3f;
    add(imu);
    if (i % 4 === 0) { const a = new common.AttitudeQuaternion(); a.timeBootMs = i; a.q1 = 0.9; a.q2 = 0.1; a.q3 = 0.3; a.q4 = 0.2; add(a); }
    if (i % 8 === 0) { const b = new common.ScaledPressure(); b.timeBootMs = i; b.pressAbs = 1000.5 - i * 1e-3; add(b); }
    if (i % 40 === 0) {
      const g = new common.GpsRawInt(); g.timeUsec = BigInt(1000000 + i * 1250); g.lat = 470000000 + i; g.lon = 90000000 + i;
      g.altEllipsoid = 450000; g.fixType = 3; add(g);
    }
  }
  return Buffer.concat(out);
}
const REG = common.REGISTRY;
async function run(sign) {
  const bytes = stream(sign);
  let best = Infinity, n = 0;
  for (let round = 0; round < 5; round++) {
    n = 0;
    const t0 = process.hrtime.bigint();
    await new Promise((done) => {
      const input = new PassThrough();
      input.pipe(new MavLinkPacketSplitter()).pipe(new MavLinkPacketParser())
        .on('data', (packet) => {
          if (sign && !packet.signature.matches(key)) throw new Error('a signature failed');
          packet.protocol.data(packet.payload, REG[packet.header.msgid]);
          n++;
        })
        .on('end', done);
      for (let at = 0; at < bytes.length; at += 4096) input.write(bytes.subarray(at, at + 4096));
      input.end();
    });
    best = Math.min(best, Number(process.hrtime.bigint() - t0) / 1e9);
  }
  console.log(`node-mavlink ${sign ? 'signed  ' : 'unsigned'}: ${n} packets in ${(best * 1e3).toFixed(1)} ms: ${(n / best / 1e3).toFixed(0)} k packets/s, ${(bytes.length / best / 1e6).toFixed(1)} MB/s`);
}
await run(false);
await run(true);
