"""The lab: experiments that rerun the thesis's figures, and the LASA handwriting benchmark."""
