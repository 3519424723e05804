"""The learning side: Hoppe data windows, the conditional GAN, training, checkpoints, generation.

Knows nothing of rigs or file formats; training needs torch, generation needs only numpy.
"""
