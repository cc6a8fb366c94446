// Test driver: opens a page in headless Chromium through the DevTools protocol (--remote-debugging-pipe: JSON
// messages separated by NUL bytes on file descriptors 3 and 4; no library needed) and waits, polling every 50 ms,
// until a JavaScript condition holds on it; then prints document.body.dataset as JSON and exits 0. Exits 1 with
// "timeout" and the last dataset when the condition does not hold within the time given.
//
//   node drive_page.js URL CONDITION MILLISECONDS PROFILE_DIR
//   e.g. node drive_page.js 'file:///tmp/p.html#play&until=1' "document.body.dataset.playing === 'no'" 60000 /tmp/profile
'use strict';
const {spawn} = require('child_process');
const [url, condition, milliseconds, profile] = process.argv.slice(2);
const chrome = spawn('chromium', ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-dev-shm-usage',
                                  '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--autoplay-policy=no-user-gesture-required',
                                  '--user-data-dir=' + profile, '--remote-debugging-pipe', 'about:blank'],
                     {stdio: ['ignore', 'ignore', 'ignore', 'pipe', 'pipe']});
const toBrowser = chrome.stdio[3], fromBrowser = chrome.stdio[4];
const pending = new Map();
let next = 0, received = '';
fromBrowser.on('data', (chunk) => {
  received += chunk.toString();
  for (let end; (end = received.indexOf('\0')) >= 0;) {
    const message = JSON.parse(received.slice(0, end));
    received = received.slice(end + 1);
    if (message.id !== undefined && pending.has(message.id)) {
      pending.get(message.id)(message);
      pending.delete(message.id);
    }
  }
});
function send(method, params, sessionId) {
  return new Promise((resolve) => {
    const message = {id: ++next, method: method, params: params || {}};
    if (sessionId) message.sessionId = sessionId;
    pending.set(message.id, resolve);
    toBrowser.write(JSON.stringify(message) + '\0');
  });
}
function finish(code, text) {
  console.log(text);
  chrome.kill('SIGKILL');
  process.exit(code);
}
(async () => {
  const target = await send('Target.createTarget', {url: 'about:blank'});
  const attached = await send('Target.attachToTarget', {targetId: target.result.targetId, flatten: true});
  const session = attached.result.sessionId;
  await send('Page.navigate', {url: url}, session);
  const start = Date.now();
  let last = '';
  while (Date.now() - start < Number(milliseconds)) {
    const reply = await send('Runtime.evaluate', {
      expression: '(() => { const d = JSON.stringify(Object.assign({}, document.body ? document.body.dataset : {})); ' +
                  'try { return [(' + condition + ') ? 1 : 0, d]; } catch (e) { return [0, d]; } })()',
      returnByValue: true}, session);
    const value = reply.result && reply.result.result ? reply.result.result.value : null;
    if (value) {
      last = value[1];
      if (value[0]) finish(0, last);
    }
    await new Promise((resolve) => setTimeout(resolve, 50));
  }
  finish(1, 'timeout ' + last);
})().catch((e) => finish(1, 'error ' + e));
