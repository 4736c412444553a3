"""The front-end's settings that a measurement may vary, as one value: `FrontEnd`.

`DEFAULT` is what every signal is made with (its values and the measurements that chose them
are in `speech.params`); `SETTINGS` names the alternatives `parlance speech check --compare`
can put beside it. The signal's shape never changes: 20 log DTW distances, one per base word.
"""

from __future__ import annotations

import dataclasses

from parlance.speech.params import (
    BASE_VOICES, CEPSTRAL_MEAN_NORMALISATION, DTW_BAND, DTW_SYMMETRIC2, FMAX, FMIN, STANDARDISE_SIGNAL,
    WEAK_EDGES,
)


@dataclasses.dataclass(frozen=True)
class FrontEnd:
    """fmin, fmax: the mel filterbank's band (Hz); cmn: per-utterance cepstral mean
    subtraction; voices: the espeak-ng voices of the shipped base words (a recording's distance
    to a base word is the mean of its distances to that word in each voice); dtw_band,
    dtw_symmetric2: the slope constraint and step pattern (speech/dtw.py); weak_edges: the
    endpointer keeps a word's weak fricatives and releases (speech/endpoint.py); standardise:
    each signal's 20 values are scaled to mean 0 and standard deviation 1."""

    fmin: float = FMIN
    fmax: float = FMAX
    cmn: bool = CEPSTRAL_MEAN_NORMALISATION
    voices: tuple[str, ...] = BASE_VOICES
    dtw_band: float = DTW_BAND
    dtw_symmetric2: bool = DTW_SYMMETRIC2
    weak_edges: bool = WEAK_EDGES
    standardise: bool = STANDARDISE_SIGNAL


DEFAULT = FrontEnd()
SETTINGS = {
    "default": DEFAULT,
    "paper": FrontEnd(fmin=20.0, fmax=8000.0, cmn=False, voices=("en-gb",), dtw_band=0.0,
                      dtw_symmetric2=False, weak_edges=False, standardise=False),
    "one-voice": FrontEnd(voices=("en-gb",)),
    "no-slope": FrontEnd(dtw_band=0.0, dtw_symmetric2=False),
    "standardised": FrontEnd(standardise=True),
    "first-round": FrontEnd(weak_edges=False, standardise=False),
}
"""default: this release; paper: the front-end before issue 12 (full band, no mean
normalisation, one base voice, unconstrained symmetric1 DTW, no weak edges); one-voice,
no-slope and first-round: the default with one of its changes undone, to show what each adds
(first-round, without the weak edges, is issue 12's first front-end); standardised: the default
with each signal standardised across the base words, measured and left out (docs/speech.md)."""
