// Hands-free listening: a voice detector on the PCM the recorder already delivers. It finds the
// start and the end of one word by its energy against the room's noise floor, and keeps a little
// before and after so the word is never cut. Pure: chunks in, events out (no DOM, no clocks).

export const DETECTOR = {
  minDbfs: -50,       // quieter than this is never speech (a quiet room sits near -60 dBFS)
  marginDb: 15,       // speech is this far above the noise floor...
  startSeconds: 0.08, // ...for this long (a click is shorter)
  endSeconds: 0.5,    // the word has ended after this much quiet (longer than a pause inside a word)
  preSeconds: 0.25,   // kept before the detected start (soft onsets)
  postSeconds: 0.2,   // kept after the last loud chunk (final fricatives)
  maxSeconds: 4,      // a word, not a sentence: cut here at the latest
};

const dbfs = (rms) => (rms > 0 ? 20 * Math.log10(rms) : -Infinity);

/**
 * `push(pcm)` takes one chunk (Float32Array at `rate`) and returns null or an event:
 * {type: "start"} when a word begins; {type: "word", pcm, seconds} when it has ended (the
 * samples from a little before its start to a little after its end); {type: "short", seconds}
 * when a sound ended before `minSeconds` of speech (a cough, a click), which is dropped.
 */
export class VoiceDetector {
  constructor(rate, minSeconds, options = {}) {
    this.rate = rate;
    this.minSeconds = minSeconds;
    this.o = { ...DETECTOR, ...options };
    this.floor = null;
    this.reset();
  }

  reset() {
    this.chunks = [];      // recent chunks (pre-roll while quiet, the whole word while speaking)
    this.samples = 0;
    this.loudRun = 0;      // seconds of consecutive loud chunks
    this.quietRun = 0;     // seconds of consecutive quiet chunks while speaking
    this.speaking = false;
    this.onset = 0;        // sample index (in this.chunks) where the loud run began
    this.wordStart = 0;    // ...and where the kept audio begins (a little earlier)
    this.lastLoudEnd = 0;  // sample index just after the last loud chunk
  }

  threshold() {
    const floor = this.floor === null ? -Infinity : this.floor;
    return Math.max(this.o.minDbfs, floor + this.o.marginDb);
  }

  push(pcm) {
    let sum = 0;
    for (let i = 0; i < pcm.length; i++) sum += pcm[i] * pcm[i];
    const level = dbfs(Math.sqrt(sum / Math.max(1, pcm.length)));
    const seconds = pcm.length / this.rate;
    const loud = level > this.threshold();
    this.chunks.push(pcm);
    this.samples += pcm.length;
    if (!this.speaking) {
      // The floor follows the quiet room (slowly up, at once down); exact zeros say nothing.
      if (!loud && Number.isFinite(level)) {
        this.floor = this.floor === null || level < this.floor ? level : this.floor + 0.05 * (level - this.floor);
      }
      this.loudRun = loud ? this.loudRun + seconds : 0;
      if (this.loudRun >= this.o.startSeconds) {
        this.speaking = true;
        this.quietRun = 0;
        const onset = this.samples - Math.round(this.loudRun * this.rate);
        this.onset = onset;
        this.wordStart = Math.max(0, onset - Math.round(this.o.preSeconds * this.rate));
        this.lastLoudEnd = this.samples;
        return { type: "start" };
      }
      this.trimPreRoll();
      return null;
    }
    if (loud) {
      this.quietRun = 0;
      this.lastLoudEnd = this.samples;
    } else {
      this.quietRun += seconds;
    }
    const long = (this.samples - this.wordStart) / this.rate >= this.o.maxSeconds;
    if (this.quietRun < this.o.endSeconds && !long) return null;
    const speech = (this.lastLoudEnd - this.onset) / this.rate;
    const end = Math.min(this.samples, this.lastLoudEnd + Math.round(this.o.postSeconds * this.rate));
    const word = this.slice(this.wordStart, end);
    this.reset();
    if (speech < this.minSeconds) return { type: "short", seconds: speech };
    return { type: "word", pcm: word, seconds: word.length / this.rate };
  }

  /** Keeps only about `preSeconds` (plus the current loud run) of audio while nobody speaks. */
  trimPreRoll() {
    const keep = Math.round((this.o.preSeconds + this.o.startSeconds) * this.rate) + 4096;
    while (this.chunks.length > 1 && this.samples - this.chunks[0].length >= keep) {
      this.samples -= this.chunks.shift().length;
    }
  }

  slice(from, to) {
    const out = new Float32Array(Math.max(0, to - from));
    let offset = 0;
    for (const c of this.chunks) {
      const lo = Math.max(from - offset, 0);
      const hi = Math.min(to - offset, c.length);
      if (hi > lo) out.set(c.subarray(lo, hi), offset + lo - from);
      offset += c.length;
    }
    return out;
  }
}
