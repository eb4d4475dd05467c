# Share of pixels of two renders whose grey values differ by more than 8 of 255.
import sys, numpy as np
from PIL import Image
a = np.asarray(Image.open(sys.argv[1]).convert("L"), dtype=float)
b = np.asarray(Image.open(sys.argv[2]).convert("L"), dtype=float)
print("%.3f%%" % (100.0 * (np.abs(a-b) > 8).mean()))
