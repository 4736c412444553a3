"""Speech: from a recorded word to the paper's 20-dimensional signal (III-A.3), and speech
databases that let simulated teachers speak real recordings.

Pipeline (all parameters, with their reasons, in `speech.params`):
    decode.py     bytes/path -> checked mono float32 at 16 kHz, or AudioError (errors.py)
    endpoint.py   trim silence from the clip's own noise floor, keeping weak fricatives and
                  releases (energy above 2 kHz); remove DC, fixed RMS
    features.py   12 MFCC (c0 dropped, 25 ms / 10 ms, 100-4000 Hz, mean subtracted); DTW
                  (dtw.py, symmetric2, slope band) to the 20 base words in 3 voices; the
                  signal is log(1 + mean distance)           -> SignalExtractor, signal_of
    frontend.py   the front-end's settings as one value (FrontEnd; named alternatives)
    database.py   DIR/<word>/<name>.{wav,flac,ogg}, one speaker, via the feature cache (cache.py);
                  unusable takes are skipped and reported
    source.py     DatabaseSource: the learner's "the takes of word w"; simulation_source()
    synthesis.py  a simulated speaker: perturbed espeak-ng + sox takes (building databases only)
    simulation_set.py  24 words x 300 distinct takes as signals, built once into the user cache:
                  what simulations speak by default, so no take comes back within a run
    check.py      cross-validated separability of a database's words, per speaker
    cli.py        `parlance speech features|check`, `parlance bench speech` (bench.py)

Design and measurements (per speaker of a development set of real people): docs/speech.md.

Shipped data (speech/data/, made by scripts/make_base_words.py and
scripts/make_speech_database.py with espeak-ng and sox; neither is needed at run time):
    base/<voice>/ the paper's 20 base words, espeak-ng en-gb, en-us and en+f3
    database/     24 teaching words x 12 takes, one simulated speaker (espeak-ng en-us+m3,
                  each take perturbed in tempo, pitch, intonation, band, reverb, padding,
                  level and background noise)
"""
