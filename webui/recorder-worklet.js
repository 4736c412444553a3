// AudioWorklet processor: forwards the microphone's PCM (channel 0) to the page in chunks,
// with each chunk's peak and RMS for the level meter. "flush" answers with whatever is left.
class PcmRecorder extends AudioWorkletProcessor {
  constructor() {
    super();
    this.chunk = new Float32Array(2048);
    this.filled = 0;
    this.port.onmessage = (e) => {
      if (e.data === "flush") {
        this.send();
        this.port.postMessage({ done: true });
      }
    };
  }

  send() {
    if (this.filled === 0) return;
    const pcm = this.chunk.slice(0, this.filled);
    let peak = 0;
    let sum = 0;
    for (let i = 0; i < pcm.length; i++) {
      const v = Math.abs(pcm[i]);
      if (v > peak) peak = v;
      sum += pcm[i] * pcm[i];
    }
    this.port.postMessage({ pcm, peak, rms: Math.sqrt(sum / pcm.length) }, [pcm.buffer]);
    this.filled = 0;
  }

  process(inputs) {
    const input = inputs[0];
    if (input && input.length > 0) {
      const x = input[0];
      for (let i = 0; i < x.length; i++) {
        this.chunk[this.filled++] = x[i];
        if (this.filled === this.chunk.length) this.send();
      }
    }
    return true;
  }
}

registerProcessor("pcm-recorder", PcmRecorder);
