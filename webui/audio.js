// Recording: the microphone is opened when the speak control is pressed (or hands-free listening
// starts) and closed when it is released (or the word has been heard): never before the person
// chose to speak. PCM arrives through an AudioWorklet, is resampled to 16 kHz mono and encoded as
// 16-bit WAV, all in the page.

export const RATE = 16000;
export const MIN_SECONDS = 0.3;

/** Why words cannot be used, in a sentence for the person (or null when they can). */
export function microphoneProblem(error) {
  if (!window.isSecureContext || !navigator.mediaDevices || !navigator.mediaDevices.getUserMedia) {
    return "Words are off: this browser only lets a page use the microphone at http://127.0.0.1 or http://localhost (or over https).";
  }
  if (!error) return null;
  const name = error.name || "";
  if (name === "NotAllowedError" || name === "SecurityError") {
    return "Words are off: the microphone is blocked for this page. Allow it in the browser's site settings (the icon left of the address) and reload; until then, teach with the buttons.";
  }
  if (name === "NotFoundError" || name === "OverconstrainedError") {
    return "Words are off: no microphone was found. Plug one in and reload; until then, teach with the buttons.";
  }
  if (name === "NotReadableError" || name === "AbortError") {
    return "Words are off: the microphone is busy or failed (another program may be using it). Teach with the buttons, or close that program and reload.";
  }
  return `Words are off: the microphone could not be opened (${name || error}). Teach with the buttons.`;
}

/** Why words cannot be used, as far as is known without asking for the microphone (an
 * insecure page, or a permission already refused), or null. */
export async function knownMicrophoneProblem() {
  const problem = microphoneProblem(null);
  if (problem) return problem;
  try {
    if (navigator.permissions && navigator.permissions.query) {
      const status = await navigator.permissions.query({ name: "microphone" });
      if (status.state === "denied") return microphoneProblem({ name: "NotAllowedError" });
    }
  } catch (e) {
    // Some browsers cannot query the microphone permission: the first speak will tell.
  }
  return null;
}

// One AudioContext for the page: a browser allows only a few dozen at once, and hands-free
// listening opens the microphone again after every move.
let shared = null;

async function sharedContext() {
  if (!shared) {
    shared = (async () => {
      const context = new AudioContext();
      await context.audioWorklet.addModule(new URL("recorder-worklet.js", import.meta.url));
      return context;
    })();
    shared.catch(() => { shared = null; }); // a later speak tries again
  }
  const context = await shared;
  if (context.state === "suspended") await context.resume();
  return context;
}

/**
 * One recording. `onLevel({peak, rms, dead})` is called for every chunk: `dead` is true while
 * the microphone has delivered nothing but exact zeros (a muted or dead input), which is not the
 * same thing as a quiet room. `onChunk(pcm)` (hands-free listening) sees every chunk too.
 */
export class Recorder {
  constructor(onLevel, onChunk = null) {
    this.onLevel = onLevel;
    this.onChunk = onChunk;
    this.context = null;
  }

  get sampleRate() {
    return this.context ? this.context.sampleRate : null;
  }

  async ensureContext() {
    this.context = await sharedContext();
    return this.context;
  }

  /** Opens the microphone and starts collecting PCM. Throws the getUserMedia error. */
  async start() {
    const context = await this.ensureContext();
    const stream = await navigator.mediaDevices.getUserMedia({
      audio: { channelCount: 1, echoCancellation: false, noiseSuppression: false, autoGainControl: false },
    });
    this.stream = stream;
    this.chunks = [];
    this.started = performance.now();
    this.peak = 0;
    this.sawSound = false;
    this.source = context.createMediaStreamSource(stream);
    this.node = new AudioWorkletNode(context, "pcm-recorder");
    this.flushed = null;
    this.node.port.onmessage = (e) => {
      if (e.data.done) {
        if (this.flushed) this.flushed();
        return;
      }
      this.chunks.push(e.data.pcm);
      this.peak = Math.max(this.peak, e.data.peak);
      if (e.data.peak > 0) this.sawSound = true;
      this.onLevel({ peak: e.data.peak, rms: e.data.rms, dead: !this.sawSound });
      if (this.onChunk) this.onChunk(e.data.pcm);
    };
    this.source.connect(this.node);
  }

  /** Closes the microphone, dropping what has not been delivered yet. */
  close() {
    if (!this.stream) return;
    this.node.port.onmessage = null;
    this.source.disconnect();
    this.node.disconnect();
    this.stream.getTracks().forEach((t) => t.stop());
    this.stream = null;
  }

  /** Stops, closes the microphone and returns {wav: Blob, seconds, peak, samples} at 16 kHz. */
  async stop() {
    const done = new Promise((resolve) => (this.flushed = resolve));
    this.node.port.postMessage("flush");
    await Promise.race([done, new Promise((r) => setTimeout(r, 300))]);
    this.close();
    const length = this.chunks.reduce((n, c) => n + c.length, 0);
    const pcm = new Float32Array(length);
    let offset = 0;
    for (const c of this.chunks) {
      pcm.set(c, offset);
      offset += c.length;
    }
    const seconds = length / this.context.sampleRate;
    const samples = await resample(pcm, this.context.sampleRate, RATE);
    return { wav: encodeWav(samples, RATE), seconds, peak: this.peak, samples };
  }
}

/** Encodes PCM recorded at the context's rate as a 16 kHz WAV. */
export async function wavOf(pcm, fromRate) {
  const samples = await resample(pcm, fromRate, RATE);
  return encodeWav(samples, RATE);
}

/** Resamples mono PCM with the browser's own (band-limited) resampler. */
export async function resample(pcm, fromRate, toRate) {
  if (pcm.length === 0) return new Float32Array(0);
  if (fromRate === toRate) return pcm;
  const frames = Math.max(1, Math.round((pcm.length * toRate) / fromRate));
  const offline = new OfflineAudioContext(1, frames, toRate);
  const buffer = offline.createBuffer(1, pcm.length, fromRate);
  buffer.copyToChannel(pcm, 0);
  const source = offline.createBufferSource();
  source.buffer = buffer;
  source.connect(offline.destination);
  source.start();
  const rendered = await offline.startRendering();
  return rendered.getChannelData(0).slice();
}

/** 16-bit PCM mono WAV. */
export function encodeWav(samples, rate) {
  const view = new DataView(new ArrayBuffer(44 + samples.length * 2));
  const text = (offset, s) => [...s].forEach((ch, i) => view.setUint8(offset + i, ch.charCodeAt(0)));
  text(0, "RIFF");
  view.setUint32(4, 36 + samples.length * 2, true);
  text(8, "WAVE");
  text(12, "fmt ");
  view.setUint32(16, 16, true);
  view.setUint16(20, 1, true); // PCM
  view.setUint16(22, 1, true); // mono
  view.setUint32(24, rate, true);
  view.setUint32(28, rate * 2, true);
  view.setUint16(32, 2, true);
  view.setUint16(34, 16, true);
  text(36, "data");
  view.setUint32(40, samples.length * 2, true);
  for (let i = 0; i < samples.length; i++) {
    const v = Math.max(-1, Math.min(1, samples[i]));
    view.setInt16(44 + i * 2, v < 0 ? v * 0x8000 : v * 0x7fff, true);
  }
  return new Blob([view.buffer], { type: "audio/wav" });
}
