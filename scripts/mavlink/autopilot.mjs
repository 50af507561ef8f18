// An autopilot stand-in on node-mavlink (an independent MAVLink implementation): it plays a
// skyfix dataset's IMU, attitude, barometer and GNSS over MAVLink at their own rates, as
// ArduPilot would to a companion computer, and decodes what skyfix sends back.
//
//   node autopilot.mjs --dataset out/sim/live --port 14550 [--key PASSPHRASE] [--log back.csv]
//                      [--summary summary.json] [--faults N] [--boot-offset-s 37.5]
//
// It sends to skyfix's udpin port (as ArduPilot's `--out udp:127.0.0.1:14550` does) and reads
// skyfix's answers on the same socket. Before skyfix speaks it sends only HEARTBEAT; the flight
// starts at skyfix's first packet, so that both sides' clocks start together. It honours
// MAV_CMD_SET_MESSAGE_INTERVAL (ACK, and the asked rate by keeping every k-th record), answers
// TIMESYNC with its boot time, and sends SYSTEM_TIME each second with the dataset's UTC (its
// "GNSS time"). Boot time is the flight time plus --boot-offset-s.
//
// --key: every packet is signed (the signing timestamp advances by at least one per packet, as
// the spec asks), and each packet skyfix sends is checked with node-mavlink's
// MavLinkPacketSignature.matches. --faults N: N bad packets among the genuine ones, spread over
// the flight, of six kinds (garbage, bad CRC, truncated, unsigned, forged, replayed); the
// summary counts each kind sent, so a test can compare them with skyfix's bad-input counts.
// --log: one CSV line per GPS_INPUT, ODOMETRY, SET_GPS_GLOBAL_ORIGIN and STATUSTEXT received.
import dgram from 'node:dgram';
import fs from 'node:fs';
import path from 'node:path';
import { PassThrough } from 'node:stream';
import {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, MavLinkPacketSignature, minimal, common,
} from 'node-mavlink';

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };

function args() {
  const a = { port: 14550, host: '127.0.0.1', bootOffsetS: 37.5, faults: 0, sysid: 1, compid: 1, tail: 3 };
  const v = process.argv.slice(2);
  for (let i = 0; i < v.length; i++) {
    const k = v[i], next = () => v[++i];
    if (k === '--dataset') a.dataset = next();
    else if (k === '--port') a.port = Number(next());
    else if (k === '--host') a.host = next();
    else if (k === '--key') a.key = next();
    else if (k === '--log') a.log = next();
    else if (k === '--summary') a.summary = next();
    else if (k === '--faults') a.faults = Number(next());
    else if (k === '--boot-offset-s') a.bootOffsetS = Number(next());
    else if (k === '--tail-s') a.tail = Number(next());
    else if (k === '--help') { console.log(fs.readFileSync(new URL(import.meta.url)).toString().split('\nimport')[0]); process.exit(0); }
    else { console.error(`autopilot: unknown option ${k} (--help)`); process.exit(2); }
  }
  if (!a.dataset) { console.error('autopilot: --dataset DIR is required'); process.exit(2); }
  return a;
}

// sensors.csv: one row per IMU sample; baro, GNSS and attitude in the rows that have them.
function readDataset(dir) {
  const lines = fs.readFileSync(path.join(dir, 'sensors.csv'), 'utf8').trim().split('\n');
  const head = lines[0].split(',');
  const col = (n) => head.indexOf(n);
  const c = Object.fromEntries(['timestamp_ns', 'gx', 'gy', 'gz', 'ax', 'ay', 'az', 'baro_alt_m', 'lat', 'lon', 'alt_m',
    'h_std_m', 'v_std_m', 'aqw', 'aqx', 'aqy', 'aqz'].map((n) => [n, col(n)]));
  const rows = [];
  for (let i = 1; i < lines.length; i++) {
    const f = lines[i].split(',');
    const num = (n) => (f[c[n]] === '' || f[c[n]] === undefined ? null : Number(f[c[n]]));
    rows.push({
      t: BigInt(f[c.timestamp_ns]),
      imu: num('gx') === null ? null : ['gx', 'gy', 'gz', 'ax', 'ay', 'az'].map(num),
      baro: num('baro_alt_m'),
      gnss: num('lat') === null ? null : { lat: num('lat'), lon: num('lon'), alt: num('alt_m'), h: num('h_std_m'), v: num('v_std_m') },
      att: num('aqw') === null ? null : ['aqw', 'aqx', 'aqy', 'aqz'].map(num),
    });
  }
  return rows;
}

// skyfix's q_world(ENU)_body(FRD) as MAVLink's q_NED_body(FRD): q_ned_enu * q_enu_body, with
// q_ned_enu the rotation that swaps x and y and flips z (w 0, x sqrt(1/2), y sqrt(1/2), z 0).
function nedQuaternion([w, x, y, z]) {
  const s = Math.SQRT1_2;
  const [aw, ax, ay, az] = [0, s, s, 0];
  return [
    aw * w - ax * x - ay * y - az * z,
    aw * x + ax * w + ay * z - az * y,
    aw * y - ax * z + ay * w + az * x,
    aw * z + ax * y - ay * x + az * w,
  ];
}

// The standard atmosphere: pressure at a height above a level of 101325 Pa.
const isaPressurePa = (h) => 101325 * Math.pow(1 - h / 44330.77, 1 / 0.190263);

const a = args();
const rows = readDataset(a.dataset);
const t0 = rows[0].t;
const key = a.key ? MavLinkPacketSignature.key(a.key) : null;
const wrongKey = MavLinkPacketSignature.key('not the key');
const sock = dgram.createSocket('udp4');
const protocol = new MavLinkProtocolV2(a.sysid, a.compid, key ? MavLinkProtocolV2.IFLAG_SIGNED : 0);
const plain = new MavLinkProtocolV2(a.sysid, a.compid, 0);
const started = process.hrtime.bigint();
const bootNs = () => process.hrtime.bigint() - started + BigInt(Math.round(a.bootOffsetS * 1e9));
let seq = 0;
let signTs = 0;  // 10 us since 2015-01-01, strictly increasing
const sent = { HEARTBEAT: 0, SYSTEM_TIME: 0, HIGHRES_IMU: 0, ATTITUDE_QUATERNION: 0, SCALED_PRESSURE: 0, GPS_RAW_INT: 0 };
const faults = { garbage: 0, bad_crc: 0, truncated: 0, unsigned: 0, forged: 0, replayed: 0 };
const received = {};
let lastSigned = null;

function sign(buf, withKey) {
  const out = Buffer.concat([buf, Buffer.alloc(MavLinkPacketSignature.SIGNATURE_LENGTH)]);
  const s = new MavLinkPacketSignature(out);
  signTs = Math.max(signTs + 1, (Date.now() - Date.UTC(2015, 0, 1)) * 100);
  s.linkId = 0;
  s.timestamp = signTs;
  s.signature = s.calculate(withKey);
  return out;
}
function frame(msg, p = protocol) {
  const buf = p.serialize(msg, seq++ & 255);
  return key && p === protocol ? sign(buf, key) : buf;
}
function send(msg, count = true) {
  const b = frame(msg);
  if (key) lastSigned = lastSigned ?? b;  // a genuine packet to replay later
  sock.send(b, a.port, a.host);
  if (count) sent[msg.constructor.MSG_NAME] = (sent[msg.constructor.MSG_NAME] ?? 0) + 1;
}

function heartbeat() {
  const m = new minimal.Heartbeat();
  m.type = 2;  // MAV_TYPE_QUADROTOR
  m.autopilot = 3;  // MAV_AUTOPILOT_ARDUPILOTMEGA
  m.baseMode = 81;
  m.customMode = 0;
  m.systemStatus = 4;
  m.mavlinkVersion = 3;
  return m;
}

// One bad packet, of the kind `i` mod 6; each is built to be counted under exactly one reason.
const cleanHeartbeat = () => plain.serialize(heartbeat(), 0);  // no 0xFD/0xFE after its marker
function fault(i) {
  const kinds = key ? ['garbage', 'bad_crc', 'truncated', 'unsigned', 'forged', 'replayed'] : ['garbage', 'bad_crc', 'truncated'];
  const kind = kinds[i % kinds.length];
  let b;
  if (kind === 'garbage') {
    b = Buffer.alloc(1 + (i * 37) % 200);
    for (let k = 0; k < b.length; k++) b[k] = (k * 131 + i * 17) % 0xfd;  // never a start marker
  } else if (kind === 'bad_crc') {
    b = cleanHeartbeat();
    b[b.length - 1] = b[b.length - 1] === 0x01 ? 0x02 : 0x01;
  } else if (kind === 'truncated') {
    const whole = cleanHeartbeat();
    b = whole.subarray(0, 1 + (i % (whole.length - 1)));
  } else if (kind === 'unsigned') {
    b = cleanHeartbeat();
  } else if (kind === 'forged') {
    b = sign(new MavLinkProtocolV2(a.sysid, a.compid, MavLinkProtocolV2.IFLAG_SIGNED).serialize(heartbeat(), seq++ & 255), wrongKey);
  } else {
    b = lastSigned;
  }
  faults[kind]++;
  sock.send(b, a.port, a.host);
}

// What skyfix sends, decoded by node-mavlink.
const rates = {};  // message id -> keep every k-th record
const log = a.log ? fs.createWriteStream(a.log) : null;
log?.write('wall_s,msg,time_usec,lat,lon,alt,horiz_accuracy,vert_accuracy,fix_type,x,y,z,quality,text,signed,signature_ok\n');
let flightStart = null;
let badSignatures = 0, unsignedFromSkyfix = 0;
const input = new PassThrough();
input.pipe(new MavLinkPacketSplitter()).pipe(new MavLinkPacketParser()).on('data', (packet) => {
  const clazz = REGISTRY[packet.header.msgid];
  const name = clazz ? clazz.MSG_NAME : `#${packet.header.msgid}`;
  received[name] = (received[name] ?? 0) + 1;
  const signed = Boolean(packet.signature);
  const ok = signed && key ? packet.signature.matches(key) : false;
  if (key && !ok) badSignatures++;
  if (key && !signed) unsignedFromSkyfix++;
  if (flightStart === null) flightStart = process.hrtime.bigint();
  if (!clazz) return;
  const m = packet.protocol.data(packet.payload, clazz);
  const wall = Number(process.hrtime.bigint() - started) / 1e9;
  if (name === 'COMMAND_LONG' && m.command === 511) {
    const id = Math.round(m._param1), interval = m._param2;
    const native = { 105: 200, 31: 50, 29: 25, 24: 5, 2: 1 }[id];
    const ack = new common.CommandAck();
    ack.command = 511;
    ack.result = native ? 0 : 3;  // ACCEPTED, or UNSUPPORTED
    ack.targetSystem = packet.header.sysid;
    ack.targetComponent = packet.header.compid;
    send(ack, false);
    if (native && interval > 0) rates[id] = Math.max(1, Math.round(native / (1e6 / interval)));
  } else if (name === 'TIMESYNC' && m.tc1 === 0n) {
    const r = new REGISTRY[111]();
    r.tc1 = bootNs();
    r.ts1 = m.ts1;
    r.targetSystem = packet.header.sysid;
    r.targetComponent = packet.header.compid;
    send(r, false);
  } else if (name === 'GPS_INPUT') {
    log?.write(`${wall},GPS_INPUT,${m.timeUsec},${m.lat},${m.lon},${m.alt},${m.horizAccuracy},${m.vertAccuracy},${m.fixType},,,,,,${signed},${ok}\n`);
  } else if (name === 'ODOMETRY') {
    log?.write(`${wall},ODOMETRY,${m.timeUsec},,,,,,,${m.x},${m.y},${m.z},${m.quality},,${signed},${ok}\n`);
  } else if (name === 'SET_GPS_GLOBAL_ORIGIN') {
    log?.write(`${wall},SET_GPS_GLOBAL_ORIGIN,,${m.latitude},${m.longitude},${m.altitude / 1000},,,,,,,,,${signed},${ok}\n`);
  } else if (name === 'STATUSTEXT') {
    log?.write(`${wall},STATUSTEXT,,,,,,,,,,,,"${m.text.replace(/\0.*$/, '')}",${signed},${ok}\n`);
  }
});
sock.on('message', (d) => input.write(d));

// The flight: every record whose flight time has come, at the asked rates.
let next = 0, imuCount = 0, attCount = 0, baroCount = 0, lastSystemTime = -1n, faultsSent = 0;
const bootAtFlight = () => bootNs() - (process.hrtime.bigint() - flightStart);
function stream() {
  if (flightStart === null) return;
  const now = process.hrtime.bigint() - flightStart;  // flight time, ns
  const boot0 = bootAtFlight();
  if (lastSystemTime < 0n || now - lastSystemTime >= 1_000_000_000n) {
    lastSystemTime = now;
    const st = new common.SystemTime();
    st.timeBootMs = Number((boot0 + now) / 1_000_000n);
    st.timeUnixUsec = (t0 + (BigInt(st.timeBootMs) * 1_000_000n - boot0)) / 1000n;
    send(st);
  }
  while (next < rows.length && rows[next].t - t0 <= now) {
    const r = rows[next++];
    const bootUs = (boot0 + (r.t - t0)) / 1000n;
    const bootMs = Number(bootUs / 1000n);
    if (r.imu && (imuCount++ % (rates[105] ?? 1)) === 0) {
      const m = new common.HighresImu();
      m.timeUsec = bootUs;
      [m.xgyro, m.ygyro, m.zgyro, m.xacc, m.yacc, m.zacc] = r.imu;
      m.fieldsUpdated = 0x3f;
      send(m);
    }
    if (r.att && (attCount++ % (rates[31] ?? 1)) === 0) {
      const m = new common.AttitudeQuaternion();
      m.timeBootMs = bootMs;
      [m.q1, m.q2, m.q3, m.q4] = nedQuaternion(r.att);
      send(m);
    }
    if (r.baro !== null && (baroCount++ % (rates[29] ?? 1)) === 0) {
      const m = new common.ScaledPressure();
      m.timeBootMs = bootMs;
      m.pressAbs = isaPressurePa(r.baro) / 100;
      m.temperature = 1500;
      send(m);
    }
    if (r.gnss) {
      const m = new common.GpsRawInt();
      m.timeUsec = bootUs;
      m.lat = Math.round(r.gnss.lat * 1e7);
      m.lon = Math.round(r.gnss.lon * 1e7);
      m.alt = Math.round(r.gnss.alt * 1000);  // the simulator's geoid is the ellipsoid
      m.altEllipsoid = Math.round(r.gnss.alt * 1000);
      m.hAcc = Math.round(r.gnss.h * 1000);
      m.vAcc = Math.round(r.gnss.v * 1000);
      m.eph = 100;
      m.epv = 150;
      m.fixType = 3;
      m.satellitesVisible = 12;
      send(m);
    }
    if (a.faults > 0 && faultsSent < a.faults && next % Math.max(1, Math.floor(rows.length / a.faults)) === 0) fault(faultsSent++);
  }
}

setInterval(() => send(heartbeat()), 1000);
send(heartbeat());
const timer = setInterval(() => {
  stream();
  if (next >= rows.length && flightStart !== null) {
    clearInterval(timer);
    while (faultsSent < a.faults) fault(faultsSent++);
    setTimeout(finish, a.tail * 1000);  // skyfix's last answers
  }
}, 2);

function finish() {
  const summary = { sent, faults, received, bad_signatures_from_skyfix: badSignatures, unsigned_from_skyfix: unsignedFromSkyfix, rates };
  if (a.summary) fs.writeFileSync(a.summary, JSON.stringify(summary, null, 1));
  console.log(`autopilot: flight played (${rows.length} records); sent ${JSON.stringify(sent)}; faults ${JSON.stringify(faults)}; received ${JSON.stringify(received)}`);
  log?.end();
  sock.close();
  process.exit(0);
}
process.on('SIGTERM', finish);
process.on('SIGINT', finish);
