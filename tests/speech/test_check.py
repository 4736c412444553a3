"""speech.check's classifier: words that share one covariance, as the learner's model assumes."""

import numpy as np

from parlance.speech.check import GaussianWords, separability


def _words_with_a_shared_loud_direction(seed=0, words=12, takes=8, dim=20):
    """Takes whose words differ a little in every direction while all of them vary a lot along
    one shared direction (a long or a quiet take is far from every base word)."""
    rng = np.random.default_rng(seed)
    loud = np.ones(dim) / np.sqrt(dim)
    centres = rng.normal(0.0, 0.5, (words, dim))
    signals = {}
    for w in range(words):
        noise = rng.normal(0.0, 0.3, (takes, dim)) + rng.normal(0.0, 8.0, (takes, 1)) * loud
        signals[f"w{w:02d}"] = centres[w] + noise
    return signals


def test_one_shared_covariance_tells_words_apart_that_a_covariance_per_word_confuses():
    report = separability(_words_with_a_shared_loud_direction())
    assert report["accuracy"] >= 0.95
    assert report["accuracy_own_covariance"] <= report["accuracy"] - 0.15


def test_the_shared_covariance_is_the_within_word_scatter_whatever_the_words_means():
    signals = _words_with_a_shared_loud_direction(seed=1)
    X = np.concatenate(list(signals.values()))
    y = np.repeat(np.arange(len(signals)), 8)
    shifted = X + 100.0 * np.eye(X.shape[1])[y % X.shape[1]]  # move each word's mean far away
    a = GaussianWords().fit(X, y)
    b = GaussianWords().fit(shifted, y)
    np.testing.assert_allclose(a.precisions_[0], b.precisions_[0], rtol=1e-9)
    assert np.all(b.predict(shifted) == y)
