from . import filter as filter
from . import lander as lander
from . import transit as transit

__version__: str
