/* indirectonly.sl - a surface that shows its one bounce of indirect light alone,
 * Cs x indirectdiffuse(): what bench/sibenik_quality.sh compares ("maxerror" 0:
 * every shading point samples its own hemisphere, the brute-force reference).
 */

surface
indirectonly(
    float samples = 256;
    float maxerror = -1)
{
    normal Nf = faceforward(normalize(N), I);

    Oi = 1;
    Ci = Cs * indirectdiffuse(P, Nf, samples, "maxerror", maxerror);
}
