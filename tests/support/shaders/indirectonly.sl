/* indirectonly.sl - a surface that shows its one bounce of indirect light alone:
 * Cs x indirectdiffuse() ("tinted" 0: the irradiance E / pi uncoloured). "maxerror" 0: every
 * shading point samples its own hemisphere, the brute-force reference. The image tests and
 * bench/sibenik_quality.sh use this one copy.
 */

surface
indirectonly(
    float samples = 256;
    float maxerror = -1;
    float tinted = 1)
{
    normal Nf = faceforward(normalize(N), I);

    Oi = 1;
    color tint = tinted != 0 ? Cs : color(1);
    Ci = tint * indirectdiffuse(P, Nf, samples, "maxerror", maxerror);
}
