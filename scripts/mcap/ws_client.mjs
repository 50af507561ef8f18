// An independent Foxglove WebSocket client for skyfix's tests: @foxglove/ws-protocol's
// FoxgloveClient over the `ws` package (both from npm, not vendored). Connects to URL, waits for
// TOPIC to be advertised, subscribes to it, and prints one line per message received:
//   advertised TOPIC SCHEMA
//   message TOPIC TIMESTAMP_NS JSON
// and exits 0 after COUNT messages (1 if none came within 20 s).
//
//   node ws_client.mjs URL TOPIC COUNT
//   node ws_client.mjs --garbage URL       # a client gone bad: junk text, a broken frame, then drops
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
import net from "node:net";

const args = process.argv.slice(2);
if (args[0] === "--garbage") {
  const url = new URL(args[1]);
  // Through the protocol: text that is not JSON, an unknown op, a subscription to no channel.
  const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  ws.on("open", () => {
    ws.send("this is not json");
    ws.send(JSON.stringify({ op: "frobnicate" }));
    ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 1, channelId: 99999 }] }));
    ws.send(Buffer.from([1, 2, 3]));
    setTimeout(() => ws.terminate(), 300);  // gone without a close frame
  });
  ws.on("message", (data, binary) => { if (!binary) console.log("status " + data.toString()); });
  ws.on("close", () => {
    // Below the protocol: bytes that are no HTTP request, then a WebSocket frame with no mask.
    const raw = net.connect(Number(url.port), url.hostname, () => {
      raw.write("\x00\x01garbage\r\n\r\n");
      const raw2 = net.connect(Number(url.port), url.hostname, () => {
        raw2.write("GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n" +
                   "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
        setTimeout(() => raw2.write(Buffer.from([0x81, 0x05, 104, 101, 108, 108, 111])), 100);
        setTimeout(() => { raw.destroy(); raw2.destroy(); console.log("garbage done"); process.exit(0); }, 400);
      });
    });
  });
  ws.on("error", (e) => { console.log("error " + e.message); process.exit(1); });
} else {
  const [url, topic, countText] = args;
  const want = Number(countText ?? 5);
  const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  const channels = new Map();
  let got = 0;
  setTimeout(() => { console.log(`timeout after ${got} messages`); process.exit(1); }, 20000);
  client.on("serverInfo", (info) => console.log("server " + info.name));
  client.on("advertise", (list) => {
    for (const c of list) {
      channels.set(c.id, c);
      if (c.topic === topic) {
        console.log(`advertised ${c.topic} ${c.schemaName}`);
        client.subscribe(c.id);
      }
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const text = new TextDecoder().decode(data);
    console.log(`message ${topic} ${timestamp} ${text}`);
    if (++got >= want) { client.close(); process.exit(0); }
  });
  client.on("error", (e) => { console.log("error " + (e?.message ?? e)); process.exit(1); });
}
