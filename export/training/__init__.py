"""Training MACVAE and ACTOR on the corpus: losses, the CPU training loop with its canonical examples
(train.py) and the validation-loss report (report.py)."""
